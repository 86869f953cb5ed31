"""Numerical stability end to end (CI-sized, llvmpipe): every stress case of app/measure/stress.py renders
without NaN or Inf and shows the bulb where a float64 march of the same rays puts it; tiling is
invisible; accel does not tunnel through thin features that classic shows."""

import dataclasses

import numpy as np
import pytest

from app.measure import stress, stress_walk
from app.model.params import Camera, RenderParams, Scene, bound_radius
from app.measure.depth_noise import measure_depth_noise
from app.reference.precision import march_float64
from app.gpu.renderer import Frame, Renderer

SIZE = 24
CASES = stress.stability_cases(SIZE)
@pytest.fixture(scope="module")
def renderer(gl_context):
    r = Renderer(gl_context, SIZE, SIZE)
    yield r
    r.release()


@pytest.fixture(scope="module")
def noise(gl_context):
    return measure_depth_noise(gl_context)


#: the float64 marches of the cases' views, shared by the methods of a view (stress.check_frame)
REFERENCES: dict = {}


@pytest.mark.parametrize("case", [pytest.param(c, id=c.name) for c in CASES])
def test_stress_case(ctx, renderer, noise, case):
    """No NaN/Inf, step counts in range, hit mask and depth as the float64 march has them (or the
    precision check warns), every pixel at distance 0 when the eye is inside the set."""
    renderer.resize(case.scene.width, case.scene.height)
    renderer.render(case.scene)
    result = stress.check_frame(case, renderer.read(), noise, references=REFERENCES)
    assert result["failures"] == []


def test_the_cases_cover_the_issue():
    names = " ".join(c.name for c in CASES)
    for needle in ("distance 0.0001", "distance 1000", "inside the set", "origin", "polar axis", "power 2 ",
                   "power 5.5", "power 16", "iterations 1 ", "iterations 64", "bailout 64", "alpha 1e-06",
                   "alpha 0.1", "steps 1 ", "steps 1000", "size 1x1", "size 17x13", "[classic]", "[accel3]",
                   "[accel5]", "power 2.001", "power 2, bailout 2, iterations 1", "power 12, bailout 64",
                   "power 14, bailout 32", "power 16, bailout 64, iterations 64"):
        assert needle in names + " ", needle


def test_check_frame_reports_nan_and_a_misplaced_bulb():
    """The checker itself can fail: NaN colour, and a frame whose hits are shifted."""
    case = next(c for c in CASES if c.name == "power 8 [classic]")
    s = case.scene
    depth, steps = march_float64(s)
    color = np.zeros((s.height, s.width, 4), np.float32)
    good = Frame(color=color, depth=depth.astype(np.float32), steps=steps.astype(np.float32))
    assert stress.check_frame(case, good)["failures"] == []
    bad = dataclasses.replace(good, color=np.full_like(color, np.nan))
    assert any("NaN" in f for f in stress.check_frame(case, bad)["failures"])
    shifted = dataclasses.replace(good, depth=np.roll(good.depth, s.width // 3, axis=1))
    assert any("hit mask" in f for f in stress.check_frame(case, shifted)["failures"])


def test_polar_axis_centre_ray(ctx, renderer):
    """The odd-sized view down the z axis: the centre pixel's ray is x = y = 0 exactly, where
    atan(0, 0) and the spherical angles are singular; it hits where the float64 march does."""
    for z in (3.0, -3.0):
        s = Scene(camera=Camera(eye=(0, 0, z), target=(0, 0, 0), up=(0, 1, 0)), width=25, height=25, method="classic")
        renderer.resize(25, 25)
        renderer.render(s)
        f = renderer.read()
        ref, _ = march_float64(s, i=np.array([12]), j=np.array([12]))
        assert np.isfinite(f.color).all()
        assert np.isfinite(ref[0]) and f.hit[12, 12]
        assert abs(f.depth[12, 12] - ref[0]) < 2e-3 * ref[0]


@pytest.mark.parametrize("method,block", [("classic", 3), ("accel", 3), ("accel", 5)])
def test_tiled_render_equals_one_dispatch(ctx, method, block):
    """Tiles of 15 x 15 (block-aligned) give exactly the image of one dispatch, odd size 47 x 31."""
    s = Scene(method=method, params=RenderParams(block=block), width=47, height=31,
              camera=Camera(eye=(0, -2.6, 0.8), target=(0, 0, 0), up=(0, 0, 1)))
    frames = []
    for tile in ((15, 15), (1920, 1080)):
        r = Renderer(ctx, 47, 31, tile=tile)
        r.render(s)
        frames.append(r.read())
        r.release()
    assert np.array_equal(frames[0].color, frames[1].color)
    assert np.array_equal(frames[0].depth, frames[1].depth)


def test_accel_does_not_tunnel_through_what_classic_shows(ctx, renderer):
    """Over seeded random views, accel's hit lies behind a thin feature that classic shows (and a
    float64 march with alpha / 1000 confirms) on at most TUNNELLED_MAX_FRACTION of classic's hits."""
    tunnelled = hits = behind = 0
    for view in stress_walk.random_views(10, 48, seed=11):
        renderer.resize(48, 48)
        renderer.render(dataclasses.replace(view, method="classic"))
        classic = renderer.read()
        for block in (3, 5):
            renderer.render(dataclasses.replace(view, method="accel", params=dataclasses.replace(view.params, block=block)))
            r = stress.compare_methods(classic, renderer.read(), view)
            tunnelled += r["tunnelled_pixels"]
            behind += r["behind_pixels"]
            hits += r["classic_hits"]
    assert hits > 10000
    assert tunnelled / hits <= stress.TUNNELLED_MAX_FRACTION


def test_tunnelling_check_finds_a_tunnel():
    """A fake accel frame whose hit is pushed far behind classic's real surface is counted."""
    view = stress_walk.random_views(1, 24, seed=3)[0]
    view = dataclasses.replace(view, method="classic")
    depth, steps = march_float64(view)
    classic = Frame(color=np.zeros((24, 24, 4), np.float32), depth=depth.astype(np.float32), steps=steps.astype(np.float32))
    assert np.isfinite(depth).sum() > 20
    pushed = np.where(np.isfinite(depth), depth * 1.5, np.inf).astype(np.float32)
    accel = dataclasses.replace(classic, depth=pushed)
    r = stress.compare_methods(classic, accel, view)
    assert r["behind_pixels"] == np.isfinite(depth).sum()
    assert r["tunnelled_pixels"] >= 0.9 * r["behind_pixels"]
    assert stress.compare_methods(classic, classic, view)["behind_pixels"] == 0


def test_stress_methods_are_accel_only(capsys):
    """classic is the yardstick of the tunnelling check, so listing it is a one-line user error."""
    from app.cli import main

    assert main(["stress", "--methods", "accel3,classic"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "accel methods only" in err[0]
    assert main(["stress", "--methods", "accel4"]) == 2
    assert "unknown method" in capsys.readouterr().err


def test_the_parameter_box_walk_finds_a_wrong_image(ctx, renderer, monkeypatch):
    """A corner of the walk passes; with the far radius of the code before the fix (min(2R, bailout),
    = R at power 2, bailout 2) the walk reports the sphere it drew."""
    from app.reference import de

    rows = stress_walk.parameter_box_walk(renderer, 16, powers=(2.0, 16.0), bailouts=(2.0, 64.0), iterations=(10,))
    assert len(rows) == 2 * 2 * 2 * 2 and not any(r["failures"] for r in rows)
    old = de.radii

    def old_far_radius(power, bailout):
        return {**old(power, bailout), "uFarRadius": min(2.0 * bound_radius(power), bailout)}

    monkeypatch.setattr(de, "radii", old_far_radius)
    rows = stress_walk.parameter_box_walk(renderer, 16, powers=(2.0,), bailouts=(2.0,), iterations=(10,),
                                     methods=("classic",))
    assert all("hit mask differs" in r["failures"][0] for r in rows)


def test_an_interrupted_stress_writes_what_it_measured(tmp_path, monkeypatch, capsys):
    """A SIGTERM (as from `timeout`) during the accel-vs-classic views, after the 18 deep-zoom renders: exit
    130, the JSON holds those 18 results and says it is incomplete, and the message starts a line of its
    own rather than landing on the progress line."""
    import json
    import os
    import signal
    import time

    from app.cli import main
    from app.measure import stress_cli

    def terminated(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(30)          # the handler interrupts this

    monkeypatch.setattr(stress_cli, "compare_over_views", terminated)
    before = signal.getsignal(signal.SIGTERM)
    out = tmp_path / "s.json"
    assert main(["stress", "--deep-only", "--size", "12", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "\nmandelbulb: interrupted after 18 steps; writing what was measured\n" in err, err[-300:]
    data = json.loads(out.read_text())
    assert data["complete"] is False and len(data["deep_zoom"]) == 18 and data["accel_vs_classic"] == []
    assert signal.getsignal(signal.SIGTERM) is before          # the handler is put back
