"""Shadow bundles (docs/shadow-bundles.md, shaders/shadow_bundle.comp): the part of a shadow ray a
bundle lets pass 3 skip holds no point where the ray's march could stop, checked with the float64
DE of app/model/de.py (which shares no code with the shaders); the image is the plain shadow
rays' image where those do not run out of steps, and costs fewer DE evaluations at a deep zoom."""

import dataclasses

import numpy as np
import pytest

from app.gpu.pass_programs import BUNDLE_COARSE, BUNDLE_TILE
from app.gpu.renderer import Renderer
from app.model import camera as cam
from app.model.de import de as de_float64
from conftest import render, small_scene


def render_with_bundles(ctx, scene, precision="float"):
    """The frame and the bundles (fine tiles, coarse tiles; rows of start, stop, ratio, steps, reach)."""
    r = Renderer(ctx, scene.width, scene.height, shadow_bundles=True, precision=precision, count_de_evaluations=True)
    try:
        r.render(scene)
        frame = r.read()
        data = np.frombuffer(r._bundles.read(), dtype="f4").reshape(-1, 8)[:, :5]
    finally:
        r.release()
    fine = -(-scene.width // BUNDLE_TILE) * -(-scene.height // BUNDLE_TILE)
    return frame, data[:fine], data[fine:]


def skipped_points(scene, frame, fine, coarse, samples=16):
    """Points of every hit pixel's shadow ray inside its bundles' parts, with their distance from
    the ray's start: the ray from the hit point P toward the light is P + u (L - P)."""
    c = scene.camera
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, scene.width, scene.height)
    j, i = np.nonzero(frame.hit)
    p = np.asarray(c.eye) + frame.depth[j, i, None].astype(np.float64) * dirs[j, i]
    light = np.asarray(scene.lights[0].position, dtype=np.float64)
    fine_row = -(-scene.width // BUNDLE_TILE)
    coarse_row = -(-scene.width // (BUNDLE_TILE * BUNDLE_COARSE))
    parts = [fine[(j // BUNDLE_TILE) * fine_row + i // BUNDLE_TILE],
             coarse[(j // (BUNDLE_TILE * BUNDLE_COARSE)) * coarse_row + i // (BUNDLE_TILE * BUNDLE_COARSE)]]
    points, dist = [], []
    for b in parts:
        use = b[:, 1] > b[:, 0]
        u = b[use, 0, None] + (np.minimum(b[use, 1], 1.0) - b[use, 0])[:, None] * np.linspace(0, 1, samples)
        way = light - p[use]
        points.append(p[use, None, :] + u[..., None] * way[:, None, :])
        dist.append(u * np.linalg.norm(way, axis=-1)[:, None])
    return np.concatenate([x.reshape(-1, 3) for x in points]), np.concatenate([x.ravel() for x in dist])


@pytest.mark.parametrize("name,precision,size", [("front", "float", 64), ("cave", "float", 64),
                                                  ("zoom-12", "double", 48)])
def test_skipped_parts_hold_no_stopping_point(ctx, name, precision, size):
    s = small_scene(name, (size, size), method="accel", shadows=True)
    frame, fine, coarse = render_with_bundles(ctx, s, precision)
    points, dist = skipped_points(s, frame, fine, coarse)
    assert len(points) > 1000          # bundles were found and skip something
    d = de_float64(points, power=s.params.power, iterations=s.params.iterations, bailout=s.params.bailout)
    # the march stops where DE < shadow alpha x distance; float32 rounding of the bundle's ends
    # and the GPU's DE allow 1 % of that margin
    assert np.all(d >= 0.99 * s.params.shadow_alpha * dist)


@pytest.mark.parametrize("name", ["front", "cave", "broccolis"])
@pytest.mark.parametrize("method", ["classic", "accel"])
def test_bundles_keep_the_image_where_rays_do_not_run_out(ctx, name, method):
    s = small_scene(name, (64, 64), method=method, shadows=True)
    plain = render(ctx, s)
    bundled = render(ctx, s, shadow_bundles=True)
    changed = np.abs(bundled.color - plain.color).max(axis=-1) > 1e-4
    assert changed[plain.hit].mean() <= 0.001


@pytest.mark.parametrize("look", [None, "artist"])
def test_bundles_save_shadow_steps_at_a_deep_zoom(ctx, look):
    """At 1e-12 from the surface every plain shadow ray runs out of its 50 steps; a ray that jumps
    over a bundle counts the steps it would have taken there (a lower bound), so it stops no sooner
    than the plain ray and is never lit where that one is dark."""
    from app.model.look import LOOKS
    s = small_scene("zoom-12", (96, 96), method="accel", shadows=True)
    s = dataclasses.replace(s, look=LOOKS[look] if look else None)
    plain = render(ctx, s, precision="double", count_de_evaluations=True)
    bundled, _, _ = render_with_bundles(ctx, s, "double")
    assert np.isfinite(bundled.color).all()
    work = lambda f: f.de_evaluations["pass3"] + f.de_evaluations.get("bundle", 0)
    assert work(bundled) < 0.93 * work(plain)   # 13 % fewer at 96 x 96 (2 % at 48 x 48)
    brightness = lambda f: f.color[..., :3].sum(axis=-1)[plain.hit]
    assert np.all(brightness(bundled) <= brightness(plain) + 1e-4)


def test_render_flag_renders_with_bundles(tmp_path):
    """`mandelbulb render --shadow-bundles` at 1e-12 in double: darker where plain rays ran out of
    steps, never lighter (the test above, through the command line)."""
    from app.cli import main
    from app.output.images import read_image
    base = ["render", "--scene", "zoom-12", "--width", "32", "--height", "32", "--look", "thesis", "--shadows"]
    assert main([*base, "--out", str(tmp_path / "plain.png")]) == 0
    assert main([*base, "--shadow-bundles", "--out", str(tmp_path / "bundled.png")]) == 0
    plain, _ = read_image(tmp_path / "plain.png")
    bundled, _ = read_image(tmp_path / "bundled.png")
    assert np.all(bundled.astype(float) <= plain.astype(float) + 1e-3)
