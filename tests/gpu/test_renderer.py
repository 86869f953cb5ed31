"""End-to-end renders on llvmpipe: every scene x method x shadows; accel agrees with classic."""

import numpy as np
import pytest

from app.model.camera import pixel_directions
from app.reference.de import de, march
from app.model.params import builtin_scenes
from helpers import render, small_scene

SCENES = ("front", "broccolis", "cave", "back")
METHODS = (("classic", 3), ("accel", 3), ("accel", 5))


def test_all_builtin_scenes_are_covered():
    assert set(SCENES) <= set(builtin_scenes())


@pytest.fixture(scope="module")
def frames(gl_context):
    """Renders shared by the tests below: (scene, method, block, shadows) -> Frame, 48 x 48."""
    out = {}
    for name in SCENES:
        for method, block in METHODS:
            for shadows in (True, False):
                out[name, method, block, shadows] = render(
                    gl_context, small_scene(name, method=method, block=block, shadows=shadows))
    assert gl_context.error == "GL_NO_ERROR"
    return out


def test_outputs_are_finite_and_show_the_bulb(frames):
    """No NaN or Inf in colour or steps; depth is finite exactly where a ray hit; the bulb is in view."""
    for key, f in frames.items():
        assert np.isfinite(f.color).all(), key
        assert np.isfinite(f.steps).all(), key
        assert not np.isnan(f.depth).any(), key
        assert (np.isfinite(f.depth) == (f.color[..., 3] == 1.0)).all(), key
        assert 0.05 < f.hit.mean(), key
        assert (f.color >= 0).all() and (f.color <= 1).all(), key


def test_whole_bulb_views_show_background_around_it(frames):
    for name in ("front", "back"):
        f = frames[name, "classic", 3, False]
        assert not f.hit[0, 0] and not f.hit[0, -1] and not f.hit[-1, 0] and not f.hit[-1, -1]  # corners
        assert f.hit[24, 24]                                                                  # centre
        assert 0.3 < f.hit.mean() < 0.9


def test_accel_agrees_with_classic(frames):
    """Hit masks agree on > 99% of pixels (the rest: rays that ran out of steps in one method);
    where both hit by the hit test, the median relative depth difference is below alpha and the 99th
    percentile within 2 alpha (both stop somewhere in the shell DE < alpha * t). Rays out of steps,
    shown at their best candidate, are left out of the depths: accel's choose among other points
    than classic's by design (docs/ao.md)."""
    for name in SCENES:
        for block in (3, 5):
            for shadows in (True, False):
                c = frames[name, "classic", 3, shadows]
                a = frames[name, "accel", block, shadows]
                assert (a.hit == c.hit).mean() > 0.99, (name, block)
                max_steps = small_scene(name).params.steps
                both = a.hit & c.hit & (a.steps < max_steps) & (c.steps < max_steps)
                rel = np.abs(a.depth[both] - c.depth[both]) / c.depth[both]
                alpha = 0.001
                assert np.median(rel) < alpha, (name, block)
                assert np.percentile(rel, 99) < 2 * alpha, (name, block)


def test_accel_never_tunnels_behind_classic(frames):
    """Where accel's hit lies behind classic's by more than alpha * t, no surface thicker than the
    epsilon lies between them: the float64 CPU DE stays above -alpha * t along the ray from
    classic's hit to accel's (classic stopped at a grazing near-miss inside the epsilon shell;
    accel rode past it, at most grazing a sliver far thinner than a pixel)."""
    checked = 0
    for name in SCENES:
        scene = small_scene(name)
        cam, p = scene.camera, scene.params
        for block in (3, 5):
            c = frames[name, "classic", 3, False]
            a = frames[name, "accel", block, False]
            both = a.hit & c.hit
            behind = both & (a.depth > c.depth * (1 + p.alpha))
            for j, i in zip(*np.nonzero(behind)):
                d = pixel_directions(cam.eye, cam.target, cam.up, cam.fov, scene.width, scene.height,
                                     i=np.array(i), j=np.array(j))
                ts = np.linspace(c.depth[j, i], a.depth[j, i], 4000)
                depth_inside = de(np.asarray(cam.eye) + ts[:, None] * d, p.power, p.iterations, p.bailout).min()
                assert depth_inside > -p.alpha * c.depth[j, i], (name, block, j, i)
                checked += 1
    assert checked < 0.01 * 48 * 48 * len(SCENES) * 2


def test_gpu_depth_matches_cpu_march_along_the_documented_ray(frames):
    """The README's camera convention and the GPU's agree: a float64 CPU march (app/reference/de.py) along
    camera.pixel_directions finds the GPU's depth and hit on most pixels (silhouettes and grazing
    rays may differ, float32 vs float64)."""
    scene = small_scene("front")
    f = frames["front", "classic", 3, False]
    cam = scene.camera
    rng = np.random.default_rng(5)
    agree = []
    for j, i in rng.integers(0, 48, size=(60, 2)):
        d = pixel_directions(cam.eye, cam.target, cam.up, cam.fov, 48, 48, i=np.array(i), j=np.array(j))
        t, steps, hit = march(cam.eye, d, scene.params)
        agree.append(hit == f.hit[j, i] and (not hit or abs(t - f.depth[j, i]) < 2e-3 * t))
    assert np.mean(agree) > 0.9


@pytest.mark.parametrize("size", [(1, 1), (2, 3), (37, 23), (50, 7)])
def test_any_size_edge_blocks(gl_context, size):
    """Widths and heights that are not multiples of the block: edge blocks agree with classic."""
    c = render(gl_context, small_scene("front", size, method="classic", shadows=False))
    for block in (3, 5):
        a = render(gl_context, small_scene("front", size, method="accel", block=block, shadows=False))
        assert a.color.shape == (size[1], size[0], 4)
        assert np.isfinite(a.color).all()
        assert (a.hit == c.hit).mean() >= 0.95 if size[0] * size[1] > 20 else (a.hit == c.hit).all()


def test_tiles_give_the_same_image(gl_context):
    """A frame drawn in small tiles equals the frame drawn in one go."""
    scene = small_scene("cave", (40, 33), method="accel", block=5, shadows=True)
    whole = render(gl_context, scene)
    tiled = render(gl_context, scene, tile=(15, 10))
    np.testing.assert_array_equal(whole.color, tiled.color)
    np.testing.assert_array_equal(whole.steps, tiled.steps)


def test_riding_factor_trades_saved_evaluations_for_fewer_passed_features(gl_context):
    """Listing 2.1's DE over-estimates near the set, so a ball of radius DE can hold a thin feature
    that a secondary ray then rides through. Riding in balls of 0.75 DE lets fewer accel rays pass a
    surface classic shows (a fine float64 march confirms the surface) and saves fewer evaluations."""
    import dataclasses

    from app.measure import stress, stress_walk
    from app.gpu.renderer import Renderer

    r = Renderer(gl_context, 128, 128, count_de_evaluations=True)
    passed, evaluations = {}, {}
    for k in (1.0, 0.75):
        passed[k] = evaluations[k] = 0
        for view in stress_walk.random_views(48, 128):
            frames = {}
            for m in ("classic", "accel"):
                r.render(dataclasses.replace(view, method=m, params=dataclasses.replace(view.params, riding_factor=k)))
                frames[m] = r.read()
            passed[k] += stress.compare_methods(frames["classic"], frames["accel"], view)["tunnelled_pixels"]
            evaluations[k] += frames["accel"].de_evaluations["pass1"] + frames["accel"].de_evaluations["pass2"]
    r.release()
    assert passed[0.75] < 0.5 * passed[1.0]          # measured here: 22 vs 146 of ~700k hit pixels
    assert evaluations[0.75] > evaluations[1.0]


def test_a_riding_factor_below_one_still_rides_from_a_far_eye(gl_context):
    """From the front view's eye (|eye| = 3.2, beyond the far radius 2) the DE drops from 2.0 to
    ~0.1 in one step; balls of 0.8 x DE spaced a full DE apart would not meet, every ring would stop
    riding after the first ball and accel would do classic's work (measured on the H100 before the
    fix: 21.3 DE/px, classic 21.2). The exact far-field ball is trusted whole, so k = 0.8 saves
    nearly what k = 1 saves."""
    import dataclasses

    from app.model.params import load_scene
    from app.gpu.renderer import Renderer

    r = Renderer(gl_context, 120, 120, count_de_evaluations=True)
    base = dataclasses.replace(load_scene("front"), width=120, height=120, shadows=False)
    work = {}
    for label, m, k in (("classic", "classic", 1.0), ("k1", "accel", 1.0), ("k0.8", "accel", 0.8)):
        r.render(dataclasses.replace(base, method=m, params=dataclasses.replace(base.params, riding_factor=k)))
        ev = r.read().de_evaluations
        work[label] = ev.get("pass1", 0) + ev["pass2"]
    r.release()
    assert work["k1"] < 0.8 * work["classic"]
    assert work["k0.8"] < work["k1"] + 0.25 * (work["classic"] - work["k1"])
