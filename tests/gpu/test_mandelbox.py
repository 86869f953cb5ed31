"""The second fractal (issue 11): a Mandelbox through the same passes. Its GLSL DE agrees with the
float64 CPU DE of app/reference/mandelbox.py, its renders agree with a float64 CPU march, a scene
selects it by the key `fractal`, and the Mandelbulb's programs do not change."""

import dataclasses

import numpy as np
import pytest

from app.cli import main
from app.gpu.de_probe import gpu_de
from app.gpu.renderer import de_defines
from app.gpu.shaders import load
from app.model import camera as cam
from app.reference import mandelbox
from app.model.params import ParameterError, RenderParams, load_scene, scene_from_dict
from helpers import render, small_scene


@pytest.mark.parametrize("iterations", [1, 4, 10, 16])
def test_gpu_de_matches_the_float64_de(ctx, rng, iterations):
    """float32 GPU against float64 CPU at points over the whole bounding ball: where the point is
    clearly outside (DE > 0.05) the values agree to 1e-4 relative (measured on llvmpipe: at most
    7e-6); the signs agree on 99%; beyond the far radius both are |p| - R."""
    params = RenderParams(iterations=iterations)
    pts = rng.uniform(-10.0, 10.0, (3000, 3))
    far = np.array([[12.0, 0, 0], [0, 0, -40.0], [300.0, 1.0, 2.0]])
    pts = np.concatenate([pts, far])
    want = mandelbox.de(pts, iterations)
    got = gpu_de(ctx, pts, params, defines={"ITERATIONS": iterations}, fractal="mandelbox")
    assert np.isfinite(got).all()
    outside = want > 0.05
    assert outside.sum() > 300
    assert np.allclose(got[outside], want[outside], rtol=1e-4, atol=1e-6)
    assert np.allclose(got[-3:], np.linalg.norm(far, axis=1) - mandelbox.BOUND_RADIUS, rtol=1e-6)
    assert np.mean(np.sign(got) == np.sign(want)) > 0.99


def test_the_set_lies_in_its_bounding_ball(rng):
    """Points of the cube's surroundings outside [-6, 6]^3 escape (their orbit leaves every bound),
    and the set reaches the cube's faces: R = 6 sqrt(3), the cube's ball, is a tight bound."""
    def bounded(c, n=40):
        z, alive = c.copy(), np.ones(len(c), bool)
        for _ in range(n):
            z = np.clip(z, -1, 1) * 2 - z
            r2 = np.maximum((z * z).sum(-1, keepdims=True), 1e-30)
            z = 2.0 * z * np.clip(np.maximum(0.25 / r2, 0.25), 0, 1) / 0.25 + c
            alive &= np.abs(z).max(-1) < 1e6
            z[~alive] = 0
        return alive
    outside = rng.uniform(-9, 9, (20000, 3))
    outside = outside[np.abs(outside).max(1) > mandelbox.CUBE_HALF_SIDE * 1.001]
    assert not bounded(outside).any()
    g = np.linspace(-mandelbox.CUBE_HALF_SIDE, mandelbox.CUBE_HALF_SIDE, 41)
    grid = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    assert np.abs(grid[bounded(grid)]).max() == mandelbox.CUBE_HALF_SIDE      # the bound is reached


def cpu_march(scene, size):
    """Sphere tracing in float64 with the CPU DE: the stop test of march.glsl (DE < alpha t), out to
    1000 R; True where the ray hits."""
    c, p = scene.camera, scene.params
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, size, size).reshape(-1, 3)
    eye = np.asarray(c.eye, np.float64)
    t = np.zeros(len(dirs))
    hit = np.zeros(len(dirs), bool)
    active = np.ones(len(dirs), bool)
    for _ in range(p.steps):
        idx = np.flatnonzero(active)
        if not idx.size:
            break
        d = mandelbox.de(eye + t[idx, None] * dirs[idx], p.iterations)
        stop = d < p.alpha * t[idx]
        hit[idx[stop]], active[idx[stop]] = True, False
        t[idx[~stop]] += d[~stop]
        active[idx[~stop][t[idx[~stop]] > 1000 * mandelbox.BOUND_RADIUS]] = False
    return hit.reshape(size, size)


@pytest.mark.parametrize("method", ["classic", "accel"])
def test_the_box_scene_renders_where_a_float64_march_hits(ctx, method):
    """The box scene through the passes: its hit mask agrees with a float64 CPU march on all but 1%
    of the pixels (measured on llvmpipe at 32 x 32: every pixel agrees), colours are finite."""
    size = 32
    scene = small_scene("box", (size, size), method=method)
    frame = render(ctx, scene)
    want = cpu_march(scene, size)
    got = frame.hit.reshape(size, size)
    differ = 100.0 * np.mean(got != want)
    assert 0.3 < want.mean() < 0.9                     # a view of the box, not of nothing or a wall
    assert differ < 1.0, f"{differ:.2f}% of the pixels disagree"
    assert np.isfinite(frame.color).all()


def test_a_scene_selects_its_fractal_by_key(ctx):
    """`fractal` picks the file the passes include; the Mandelbulb's programs stay as they were
    (no FRACTAL in their defines, so their source and cache key are the same)."""
    box = load_scene("box")
    assert box.fractal == "mandelbox" and load_scene("front").fractal == "mandelbulb"
    assert de_defines(box)["FRACTAL"] == "mandelbox" and "FRACTAL" not in de_defines(load_scene("front"))
    src = load("march_pass.comp", de_defines(box))
    names = {p.name for p in src.files}
    assert "mandelbox.glsl" in names and "mandelbulb.glsl" not in names and "#define FRACTAL" not in src.text
    assert "mandelbulb.glsl" in {p.name for p in load("march_pass.comp", de_defines(load_scene("front"))).files}
    bulb = render(ctx, small_scene("front", (24, 24)))
    as_box = render(ctx, dataclasses.replace(small_scene("front", (24, 24)), fractal="mandelbox"))
    assert not np.array_equal(bulb.color, as_box.color)


def test_an_unknown_fractal_is_one_line(tmp_path, capsys):
    with pytest.raises(ParameterError, match="fractal must be one of mandelbulb, mandelbox"):
        scene_from_dict({"fractal": "menger"})
    with pytest.raises(ParameterError, match="fractal must be a string"):
        scene_from_dict({"fractal": 3})
    bad = tmp_path / "bad.json"
    bad.write_text('{"fractal": "../de"}')
    assert main(["render", "--scene", str(bad), "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mandelbulb: error:") and "fractal" in err




def test_render_draws_the_box_scene_file(tmp_path):
    """`mandelbulb render --scene box` draws the Mandelbox: the command line keeps the scene's
    fractal, so the EXR's alpha (1 where a ray hit) is where a float64 march hits (all but 1%)."""
    from app.output.images import read_image

    out = tmp_path / "box.exr"
    assert main(["render", "--scene", "box", "--width", "24", "--height", "24", "--out", str(out)]) == 0
    pixels, channels = read_image(out)
    want = cpu_march(small_scene("box", (24, 24)), 24)
    assert channels[3] == "A" and np.mean((pixels[..., 3] > 0) == want) > 0.99
