"""The shading choices of issue 12, section 2 (app/model/shading.py): the AO term, what an exhausted ray
shows, and refined hits. Each is checked against an expectation that does not come from the code
under test: a float64 CPU march written here, the other method's image, or the image without the
feature.

What correct images look like: with `--ao de` the bulb is lit as with Eq. 5.1 on average but
without block-shaped steps in its shading; with `--exhausted best` the cave's dark, deep crevice
(rays out of steps, drawn as background before) is bulb, not background.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from app.model import camera as cam
from app.reference import de as cpu_de
from app.cli import main
from app.model.params import ParameterError, scene_from_dict
from helpers import ROOT, render, small_scene


def scene(name, size, **kw):
    shading = {k: kw.pop(k) for k in ("ao", "exhausted", "refine_hits") if k in kw}
    return dataclasses.replace(small_scene(name, size, **kw), **shading)


def occlusion(ctx, name, size, method, ao, **kw):
    """(AO factor per pixel, hit mask): the colour with `ao` over the colour without AO, on hits lit
    brightly enough for the ratio to mean something."""
    with_ao = render(ctx, scene(name, size, method=method, shadows=False, ao=ao, **kw))
    without = render(ctx, scene(name, size, method=method, shadows=False, ao="none", **kw))
    lit = without.color[..., :3].sum(-1)
    ok = with_ao.hit & without.hit & (lit > 0.05)
    factor = np.where(ok, with_ao.color[..., :3].sum(-1) / np.where(ok, lit, 1.0), 0.0)
    return factor, ok


def test_de_ao_depends_on_the_hit_point_not_the_march(ctx):
    """The AO factor itself (colour with AO / colour without) of accel against classic, both with
    refined hits (so that they shade nearly the same point). Eq. 5.1's differs by whole steps
    (1/50) where a pixel's march began elsewhere; the DE term depends only on the hit point, so it
    differs less on average, and on 95 % of the pixels by under 0.025. (Without refined hits the
    hit points themselves differ by ~3e-4 t and the DE term, Lipschitz in them, follows: docs/ao.md.)"""
    size = (72, 72)
    diffs = {}
    for ao in ("steps", "de"):
        a, a_ok = occlusion(ctx, "broccolis", size, "accel", ao, exhausted="best", refine_hits=True)
        c, c_ok = occlusion(ctx, "broccolis", size, "classic", ao, exhausted="best", refine_hits=True)
        both = a_ok & c_ok
        assert both.mean() > 0.5
        diffs[ao] = np.abs(a - c)[both]
    assert diffs["de"].mean() < 0.75 * diffs["steps"].mean(), {k: v.mean() for k, v in diffs.items()}
    assert np.percentile(diffs["de"], 95) < 0.025
    assert np.percentile(diffs["steps"], 95) >= 0.0199      # whole steps: the artefact is there


def test_de_ao_darkens_crevices_not_open_surface(ctx):
    """AO in [0, 1]; the front view's outer buds (reached in few steps) are more open than the
    crevices (many steps): the DE term agrees with Eq. 5.1 on which pixels are occluded."""
    factor, ok = occlusion(ctx, "front", (64, 64), "classic", "de")
    steps = render(ctx, scene("front", (64, 64), method="classic", shadows=False)).steps
    assert ok.sum() > 500
    assert factor[ok].min() >= 0.0 and factor[ok].max() <= 1.0 + 1e-5
    few, many = ok & (steps <= np.percentile(steps[ok], 25)), ok & (steps >= np.percentile(steps[ok], 75))
    assert factor[few].mean() > factor[many].mean() + 0.05


# -- exhausted rays ----------------------------------------------------------------------------------
def cpu_best_candidate_march(eye, dirs, p):
    """The rule written anew, in float64 on the CPU (app/reference/de.py's DE): march as Eq. 5.4 from t = 0 to
    the hit region's exit; a ray out of steps inside it shows the evaluated point of smallest DE/t.
    Returns (depth, exhausted); depth = +inf on a miss."""
    radius = cpu_de.hit_region_radius(p.power, p.alpha, eye)
    depth, exhausted = np.full(len(dirs), np.inf), np.zeros(len(dirs), bool)
    for k, d in enumerate(dirs):
        b = d @ eye
        disc = b * b - (eye @ eye - radius * radius)
        if disc < 0.0 or -b + np.sqrt(disc) < 0.0:
            continue
        t_out, t, best = -b + np.sqrt(disc), 0.0, (np.inf, None)
        for _ in range(p.steps):
            dist = float(cpu_de.de(eye + t * d, p.power, p.iterations, p.bailout))
            if dist < p.alpha * t:
                depth[k] = t
                break
            if t > 0.0 and dist / t < best[0]:
                best = (dist / t, t)
            t += dist
            if t > t_out:
                break
        else:
            exhausted[k] = best[1] is not None
            depth[k] = best[1] if best[1] is not None else np.inf
    return depth, exhausted


@pytest.mark.parametrize("method", ["classic", "accel"])
def test_exhausted_best_shows_the_smallest_de_over_t(ctx, method):
    """With few steps (15) many of the cave's rays run out. Where the CPU march says a ray ran out,
    the GPU shows a hit (no miss), at the CPU's candidate within 1e-3 relative depth on >= 90 % of
    them (float32 and float64 marches may pick neighbouring points where two are nearly as good):
    every pixel with classic, the block centres with accel (its other pixels march from their riding
    distance, so they evaluate, and choose among, other points). With `miss` (the thesis' rule)
    those pixels are background."""
    size = (24, 24)
    s = scene("cave", size, method=method, steps=15, exhausted="best")
    gpu = render(ctx, s)
    c = s.camera
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, *size).reshape(-1, 3)
    depth, exhausted = cpu_best_candidate_march(np.asarray(c.eye, float), dirs, s.params)
    depth, exhausted = depth.reshape(size[1], size[0]), exhausted.reshape(size[1], size[0])
    assert exhausted.mean() > 0.2              # the case under test is common here
    assert gpu.hit[exhausted].mean() >= 0.99
    judged = exhausted.copy()
    if method == "accel":
        judged[:] = False
        judged[1::3, 1::3] = exhausted[1::3, 1::3]
        assert judged.sum() >= 10
    rel = np.abs(gpu.depth[judged] - depth[judged]) / depth[judged]
    assert np.mean(rel < 1e-3) >= 0.9, np.percentile(rel, [50, 90])
    thesis = render(ctx, dataclasses.replace(s, exhausted="miss"))
    assert not thesis.hit[exhausted & (gpu.steps >= s.params.steps)].any()


def test_exhausted_best_removes_accel_classic_mask_disagreement(ctx):
    """Accel and classic run out of steps at different places: with `miss` their hit masks differ,
    with `best` they differ on at most a fifth as many pixels; the block centres (accel's primary
    rays, which pass 1 hands to pass 2 at their candidate) show exactly classic's depth."""
    size = (96, 96)
    disagree = {}
    for rule in ("miss", "best"):
        a = render(ctx, scene("cave", size, method="accel", exhausted=rule))
        c = render(ctx, scene("cave", size, method="classic", exhausted=rule))
        disagree[rule] = float(np.mean(a.hit != c.hit))
    assert disagree["miss"] > 0.002
    assert disagree["best"] <= 0.2 * disagree["miss"], disagree
    centres = (slice(1, None, 3), slice(1, None, 3))
    ran_out = c.steps[centres] >= scene("cave", size).params.steps
    assert ran_out.sum() > 20
    np.testing.assert_array_equal(a.depth[centres][ran_out], c.depth[centres][ran_out])


def test_rings_that_ride_to_the_end_of_an_exhausted_primary_ray_agree_with_classic(ctx):
    """A narrow view into the cave (fov / 4, as the middle of a 320 px image): secondary rays ride
    along an exhausted primary ray to the end of its steps. They are shown where they rode to, as
    classic shows its own candidate there; drawn as misses they differed on 0.19 % of the pixels."""
    from app.model.params import load_scene
    cam0 = load_scene("cave").camera
    narrow = dataclasses.replace(cam0, fov=cam0.fov / 4)
    a = render(ctx, scene("cave", (80, 80), method="accel", camera=narrow))
    c = render(ctx, scene("cave", (80, 80), method="classic", camera=narrow))
    assert (c.steps >= 50).mean() > 0.02
    assert np.mean(a.hit != c.hit) <= 0.0005


def test_refined_hits_bring_accel_and_classic_to_the_same_point(ctx):
    """Refined hits: accel's and classic's depths (hit in both) agree at least 4x more closely
    (median relative difference), and a refined hit is where a march with the finer threshold
    alpha / 256 (and 1000 steps) stops, which the plain hit is not: within 1e-3 of its depth on most
    pixels hit by both (the rest: rays whose refinement ran out of steps and kept its best candidate)."""
    size = (64, 64)
    out = {}
    for refine in (False, True):
        a = render(ctx, scene("front", size, method="accel", shadows=False, refine_hits=refine))
        c = render(ctx, scene("front", size, method="classic", shadows=False, refine_hits=refine))
        both = a.hit & c.hit
        out[refine] = (np.median(np.abs(a.depth[both] - c.depth[both]) / c.depth[both]), c)
    assert out[True][0] < 0.25 * out[False][0], (out[True][0], out[False][0])
    s = scene("front", size, method="classic", shadows=False)
    fine = render(ctx, dataclasses.replace(s, params=dataclasses.replace(s.params, alpha=s.params.alpha / 256, steps=1000)))

    def agreeing(f):
        both = f.hit & fine.hit
        return np.mean(np.abs(f.depth[both] - fine.depth[both]) / fine.depth[both] <= 1e-3)
    assert agreeing(out[True][1]) >= 0.85 and agreeing(out[False][1]) <= 0.10


# -- input -----------------------------------------------------------------------------------------
def test_scene_file_keys_are_checked():
    s = scene_from_dict({"ao": "de", "exhausted": "best", "refine_hits": True})
    assert (s.ao, s.exhausted, s.refine_hits) == ("de", "best", True)
    for bad in ({"ao": "ssao"}, {"exhausted": 1}, {"refine_hits": "yes"}, {"ao": None}):
        with pytest.raises(ParameterError):
            scene_from_dict(bad)


@pytest.mark.parametrize("argv", [["render", "--ao", "ssao"], ["render", "--exhausted", "hit"],
                                  ["bench", "--ao", "x"]])
def test_bad_flags_are_one_line_errors(argv, capsys, tmp_path):
    assert main([*argv, "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mandelbulb: error:")
    assert not any(tmp_path.iterdir())


def test_render_flags_reach_the_scene(tmp_path):
    from app.cli.commands import build_parser, scene_from_args
    args = build_parser().parse_args(["render", "--ao", "de", "--exhausted", "best", "--refine-hits"])
    s = scene_from_args(args)
    assert (s.ao, s.exhausted, s.refine_hits) == ("de", "best", True)
    s = scene_from_args(build_parser().parse_args(["render"]))
    assert (s.ao, s.exhausted, s.refine_hits) == ("steps", "best", False)


# -- the thesis look, one flag away --------------------------------------------------------------
THESIS_GOLDEN = ROOT / "captures" / "golden" / "thesis"


@pytest.mark.parametrize("name", ["front", "broccolis", "cave", "back"])
@pytest.mark.parametrize("method", ["classic", "accel3"])
def test_thesis_look_is_one_flag_away(ctx, request, name, method):
    """`--exhausted miss` (with the default `--ao steps`) draws the images this program drew before
    exhausted rays showed their best candidate: captures/golden/thesis/, the golden images of then
    (64 x 64, shadows on), same tolerance as tests/test_golden.py. The cave shows its deep crevice
    as background blue there (rays out of steps), where the default draws dark bulb."""
    import OpenImageIO as oiio
    from app.output.images import write_frame
    from helpers import FAIL_PERCENT, FAIL_THRESHOLD

    frame = render(ctx, scene(name, (64, 64), method=method[:-1] if method != "classic" else method,
                              block=3, shadows=True, exhausted="miss"))
    expected = THESIS_GOLDEN / f"{name}_{method}_shadows.png"
    if request.config.getoption("--regen-golden"):
        write_frame(frame, expected)
        return
    actual = request.config.rootpath / "tests" / "_failures" / f"thesis_{name}_{method}.actual.png"
    actual.parent.mkdir(exist_ok=True)
    write_frame(frame, actual)
    result = oiio.ImageBufAlgo.compare(oiio.ImageBuf(str(actual)), oiio.ImageBuf(str(expected)),
                                       FAIL_THRESHOLD, FAIL_THRESHOLD / 2)
    assert 100.0 * result.nfail / (64 * 64) <= FAIL_PERCENT, f"see {actual}"
    actual.unlink()
