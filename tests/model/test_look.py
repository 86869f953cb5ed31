"""The look (app/model/look.py): each shading feature against an independent expectation, each compiled out
when off, the thesis look one flag away, and scene files and flags that set it.

What a correct image looks like: `thesis` is the grey-beige bulb of the golden images; `artist`
colours the buds bone, amber and teal-blue from the orbit trap, softens light 1's shadow edges into
penumbrae and is brighter in the mid-tones (sRGB encoding of linear light)."""

import dataclasses
import json

import numpy as np
import pytest

from app.model import camera as cam
from app.cli import main
from app.reference.de import radii
from app.output.images import read_image
from app.model.look import LOOKS, THESIS, Look, look_from_json
from app.model.params import ParameterError, load_scene, scene_from_dict
from app.gpu.renderer import Renderer
from helpers import ROOT, linear_to_srgb, render, small_scene


def looked(scene, **kw):
    return dataclasses.replace(scene, look=dataclasses.replace(THESIS, **kw))


# -- features against independent expectations --------------------------------------------------

def test_srgb_encodes_the_lit_colour_exactly(ctx):
    """sRGB alone: every hit pixel is the IEC 61966-2-1 encoding (numpy, float64) of the thesis
    look's value, and the background stays as it was (display values already)."""
    scene = small_scene("broccolis", (48, 48))
    plain, srgb = render(ctx, scene), render(ctx, looked(scene, srgb=True))
    hit = plain.hit
    assert hit.mean() > 0.3 and np.array_equal(hit, srgb.hit)
    expected = linear_to_srgb(plain.color[..., :3].astype(np.float64))
    assert np.abs(srgb.color[..., :3][hit] - expected[hit]).max() < 2e-5
    assert np.array_equal(srgb.color[~hit], plain.color[~hit])


def orbit_trap_albedo(p, power=8.0, iterations=10, bailout=2.0):
    """float64 mirror of shaders/orbit_trap.glsl, written from its comment (the bulb's trig map)."""
    escape = radii(power, bailout)["uEscapeRadius"]
    z = p.copy()
    trap = np.concatenate([np.abs(z), (z * z).sum(-1, keepdims=True)], -1)
    live = np.ones(len(p), bool)
    for _ in range(iterations):
        live &= (z * z).sum(-1) <= escape * escape
        r = np.linalg.norm(z, axis=-1)
        theta = np.arccos(np.clip(z[:, 2] / np.maximum(r, 1e-300), -1, 1)) * power
        phi = np.arctan2(z[:, 1], z[:, 0]) * power
        zn = (r ** power)[:, None] * np.stack([np.sin(theta) * np.cos(phi), np.sin(phi) * np.sin(theta),
                                               np.cos(theta)], -1) + p
        z = np.where(live[:, None], zn, z)
        t = np.concatenate([np.abs(z), (z * z).sum(-1, keepdims=True)], -1)
        trap = np.where(live[:, None], np.minimum(trap, t), trap)
    mix = lambda a, b, w: a + (b - a) * np.clip(w, 0, 1)[:, None]
    a = np.broadcast_to(np.array([0.85, 0.80, 0.72]), p.shape)
    a = mix(a, np.array([0.20, 0.52, 0.58]), 2.0 * trap[:, 1])
    a = mix(a, np.array([0.18, 0.28, 0.66]), 2.0 * trap[:, 2] ** 2)
    return mix(a, np.array([0.95, 0.55, 0.22]), trap[:, 3] ** 3)


def test_orbit_trap_colour_is_the_trap_of_the_hit_point(ctx):
    """Trap colour alone multiplies the thesis look's colour by the albedo of the hit point's orbit:
    against a float64 mirror at the hit points (from the render's depth), median error < 0.01,
    90 % of pixels within 0.05 (float32 orbits drift near the surface), and the colour varies."""
    scene = small_scene("broccolis", (48, 48), method="classic")
    plain, trap = render(ctx, scene), render(ctx, looked(scene, orbit_trap=True))
    c = scene.camera
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, 48, 48)
    rgb = plain.color[..., :3]
    ok = plain.hit & np.all((rgb > 0.05) & (rgb < 0.95), axis=-1)
    assert ok.sum() > 200
    points = np.asarray(c.eye) + plain.depth[ok][:, None].astype(np.float64) * dirs[ok]
    measured = trap.color[..., :3][ok] / rgb[ok]
    err = np.abs(measured - orbit_trap_albedo(points)).max(axis=-1)
    assert np.median(err) < 0.01 and np.percentile(err, 90) < 0.05, (np.median(err), np.percentile(err, 90))
    assert measured.std(axis=0).max() > 0.05          # not one flat colour


def test_soft_shadow_is_the_hard_shadow_with_a_penumbra(ctx):
    """The soft shadow is the hard shadow's march with a penumbra term: 0 exactly where the hard one
    is 0 and at most 1 elsewhere, so per pixel soft <= hard <= unshadowed (the penumbra grows out of
    the hard shadow's edge, Quilez's outer penumbra); with k = 2 many lit pixels are darkened,
    with k = 256 the image is close to the hard shadow."""
    scene = small_scene("broccolis", (64, 64), method="classic")
    none = render(ctx, dataclasses.replace(scene, shadows=False)).color[..., :3]
    hard = render(ctx, scene).color[..., :3]
    soft = render(ctx, looked(scene, soft_shadows=True, penumbra=2.0)).color[..., :3]
    sharp = render(ctx, looked(scene, soft_shadows=True, penumbra=256.0)).color[..., :3]
    assert np.all(soft <= hard + 1e-6) and np.all(hard <= none + 1e-6)
    assert np.all(soft[np.all(hard == 0, -1)] == 0)
    penumbra = np.all(soft < hard - 0.01, axis=-1)
    assert penumbra.mean() > 0.05
    assert np.abs(sharp - hard).mean() < 0.25 * np.abs(soft - hard).mean()


def test_features_are_compiled_out_when_off(ctx):
    """Off, a feature leaves no trace in pass 3: no penumbra uniform without soft shadows (nor with
    shadows off), and the trap's evaluation is counted only when it is on (one per hit pixel)."""
    scene = small_scene("front", (32, 32), method="classic")

    def pass3(s):
        r = Renderer(ctx, 32, 32, count_de_evaluations=True)
        try:
            r.render(s)
            f = r.read()
            return r.programs_for(s)["pass3"].glo, f.de_evaluations["pass3"], int(f.hit.sum())
        finally:
            r.release()

    glo, base, _ = pass3(scene)
    assert "uPenumbra" not in glo
    glo, _, _ = pass3(looked(scene, soft_shadows=True))
    assert "uPenumbra" in glo
    glo, _, _ = pass3(looked(dataclasses.replace(scene, shadows=False), soft_shadows=True))
    assert "uPenumbra" not in glo
    _, trap, hits = pass3(looked(scene, orbit_trap=True))
    assert hits > 100 and trap - base == hits
    _, srgb, _ = pass3(looked(scene, srgb=True))
    assert srgb == base


# -- the thesis look one flag away; the default ---------------------------------------------------

def test_thesis_look_is_the_api_default_and_one_flag_away(ctx, tmp_path):
    """`render --look thesis` draws exactly what a Scene without a look draws (the golden images'
    look); without the flag the command draws the artist look."""
    scene = small_scene("cave", (40, 40))
    for argv, look in (([ "--look", "thesis"], None), ([], LOOKS["artist"])):
        out = tmp_path / f"{len(argv)}.exr"
        assert main(["render", "--scene", "cave", "--width", "40", "--height", "40", "--out", str(out)] + argv) == 0
        pixels, _ = read_image(out)
        expected = render(ctx, dataclasses.replace(scene, look=look)).color
        assert np.array_equal(pixels[..., :4], expected)
    assert not np.array_equal(render(ctx, scene).color, expected)


def test_flags_override_the_preset_and_the_file(tmp_path):
    d = json.loads((load_scene.__globals__["SCENE_DIR"] / "front.json").read_text())
    d["look"] = {"orbit_trap": True, "samples": 4, "penumbra": 8}
    f = tmp_path / "s.json"
    f.write_text(json.dumps(d))
    from app.cli.commands import build_parser, scene_from_args
    look = scene_from_args(build_parser().parse_args(["render", "--scene", str(f)])).look
    assert look == Look(orbit_trap=True, samples=4, penumbra=8.0)
    look = scene_from_args(build_parser().parse_args(["render", "--scene", str(f), "--look", "artist",
                                                      "--no-srgb", "--samples", "9"])).look
    assert look == dataclasses.replace(LOOKS["artist"], srgb=False, samples=9)


def test_scene_files_carry_the_look():
    assert look_from_json("thesis") == THESIS and look_from_json(None) is None
    s = scene_from_dict({"look": {"soft_shadows": True, "filter": "box"}})
    assert s.look == Look(soft_shadows=True, filter="box")
    assert scene_from_dict(json.loads(s.to_json())).look == s.look     # round trip (PNG metadata)
    for bad, needle in (("glossy", "unknown look"), ({"shine": 1}, "unknown key"), ({"srgb": 1}, "true or false"),
                        ({"penumbra": True}, "penumbra"), ({"samples": 0}, "samples"), ({"samples": 2.0}, "samples"),
                        ({"filter": "sinc"}, "filter"), (3, "preset name")):
        with pytest.raises(ParameterError, match=needle):
            scene_from_dict({"look": bad})


@pytest.mark.parametrize("args,needle", [
    (["--samples", "0"], "samples"), (["--samples", "2000"], "samples"), (["--penumbra", "nan"], "penumbra"),
    (["--penumbra", "0.5"], "penumbra"), (["--look", "glossy"], "invalid choice"), (["--filter", "sinc"], "invalid choice")])
def test_bad_look_flags_are_one_line(tmp_path, capsys, args, needle):
    out = tmp_path / "x.png"
    assert main(["render", "--out", str(out)] + args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mandelbulb: error:") and needle in err[0]
    assert not out.exists()


def test_every_look_flag_is_in_the_readme():
    import argparse
    from pathlib import Path
    from app.model.look import add_look_arguments
    readme = (ROOT / "README.md").read_text()
    p = argparse.ArgumentParser()
    add_look_arguments(p)
    flags = [s for a in p._actions for s in a.option_strings if s.startswith("--") and s != "--help"]
    assert len(flags) >= 7
    for flag in flags:
        assert f"`{flag}" in readme, flag
