"""Shadow bundles (docs/shadow-bundles.md, shaders/shadow_bundle.comp), which double builds march
wherever a scene has shadows (app/gpu/pass_programs.py marches_bundles): the part of a shadow ray a
bundle lets pass 3 skip holds no point where the ray's march could stop, checked with the float64
DE of app/reference/de.py (which shares no code with the shaders); at a deep zoom, where plain rays
run out of steps, the shadows are those of an independent float64 march to the light."""

import dataclasses

import numpy as np
import pytest

from app.gpu.pass_programs import BUNDLE_COARSE, BUNDLE_TILE
from app.gpu.renderer import Renderer
from app.model import camera as cam
from app.model.params import load_scene
from app.reference.de import de as de_float64
from helpers import render, small_scene


def under_front_lights(scene):
    """A deep-zoom scene under the front view's lights, where light 1 is shadowed (the zoom scene
    files light their surface from where it is not): the case the bundles exist for."""
    return dataclasses.replace(scene, lights=load_scene("front").lights)


def render_with_bundles(ctx, scene):
    """The double build's frame and its bundles (fine tiles, coarse tiles; rows of start, stop, ratio)."""
    r = Renderer(ctx, scene.width, scene.height, precision="double", count_de_evaluations=True)
    try:
        r.render(scene)
        frame = r.read()
        data = np.frombuffer(r._bundles.read(), dtype="f4").reshape(-1, 8)[:, :3]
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


@pytest.mark.parametrize("name,size", [("front", 64), ("cave", 64), ("zoom-12", 48)])
def test_skipped_parts_hold_no_stopping_point(ctx, name, size):
    s = small_scene(name, (size, size), method="accel", shadows=True)
    frame, fine, coarse = render_with_bundles(ctx, s)
    points, dist = skipped_points(s, frame, fine, coarse)
    assert len(points) > 1000          # bundles were found and skip something
    d = de_float64(points, power=s.params.power, iterations=s.params.iterations, bailout=s.params.bailout)
    # the march stops where DE < shadow alpha x distance; float32 rounding of the bundle's ends
    # and the GPU's DE allow 1 % of that margin
    assert np.all(d >= 0.99 * s.params.shadow_alpha * dist)


def light0_shadowed(ctx, scene, precision):
    """Where light 0's shadow darkens a hit pixel (AO off: the shadow is the only difference), and
    the frame without shadows."""
    s = dataclasses.replace(scene, ao="none", look=None)
    off = render(ctx, dataclasses.replace(s, shadows=False), precision=precision)
    on = render(ctx, dataclasses.replace(s, shadows=True), precision=precision)
    return (off.color[..., :3].sum(-1) - on.color[..., :3].sum(-1)) > 1e-4, off


@pytest.mark.parametrize("name", ["zoom-6", "zoom-9", "zoom-12"])
def test_deep_zoom_shadows_agree_with_a_cpu_march_to_the_light(ctx, name):
    """At 1e-9 and 1e-12 from the surface the DE grows about 0.13 per unit along light 0's rays (its
    gradient there is 0.19, not 1), so a ray needs 130-190 plain steps to reach the first point that
    passes the hit test, 3.8e-5 away: a plain ray runs out of its 50 and counts lit, on every pixel.
    The bundles' shared march reaches it for the whole tile and the ray spends none of its steps in
    the bundle's part. At 1e-6 most rays must also cross a gap between the fine and the coarse bundle
    on their own: with the view ray's 50 steps 8 % of the sampled rays ran out, with double's 4 x 50
    (shadow_step_factor) none. Checked on hit pixels against app/reference/march.py
    (float64, its own DE, 3000 steps, the scene's shadow alpha), which shares no code with the shaders.
    The front view's lights (`under_front_lights`)."""
    from app.reference.march import reference_march
    s = under_front_lights(small_scene(name, (96, 96), method="accel", shadows=True))
    dark, off = light0_shadowed(ctx, s, "double")
    c = s.camera
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, s.width, s.height)
    j, i = np.nonzero(off.hit)
    pick = slice(None, None, max(1, len(j) // 48))
    j, i = j[pick], i[pick]
    p = np.asarray(c.eye) + off.depth[j, i, None].astype(np.float64) * dirs[j, i]
    light = np.asarray(s.lights[0].position, dtype=np.float64)
    depth = float(np.linalg.norm(np.subtract(c.target, c.eye)))
    expected = []
    for k in range(len(j)):
        way = light - p[k]
        dist = float(np.linalg.norm(way))
        u = way / dist
        t, decided = reference_march(p[k] + 1e-3 * depth * u, u[None], s.params.power, s.params.iterations,
                                     s.params.shadow_alpha)
        assert decided[0]
        expected.append(bool(t[0] < dist))
    expected = np.array(expected)
    assert expected.mean() > 0.5                       # the view does lie in light 0's shadow
    assert (dark[j, i] == expected).mean() >= 0.95, f"{(dark[j, i] == expected).mean():.2f} agree"


def test_render_in_double_shadows_a_deep_zoom(tmp_path):
    """`mandelbulb render` at 1e-12 (double, by auto precision) with --shadows, under the front view's
    lights: light 0's shadow darkens most of the view, as the CPU march above says it must."""
    import json
    from app.cli import main
    from app.output.images import read_image
    scene = under_front_lights(load_scene("zoom-12")).to_dict()
    (tmp_path / "zoom-12.json").write_text(json.dumps({k: scene[k] for k in ("name", "camera", "lights")}))
    base = ["render", "--scene", str(tmp_path / "zoom-12.json"), "--width", "96", "--height", "96", "--look", "thesis"]
    assert main([*base, "--no-shadows", "--out", str(tmp_path / "lit.png")]) == 0
    assert main([*base, "--shadows", "--out", str(tmp_path / "shadowed.png")]) == 0
    lit, _ = read_image(tmp_path / "lit.png")
    shadowed, _ = read_image(tmp_path / "shadowed.png")
    darker = lit[..., :3].sum(-1) - shadowed[..., :3].sum(-1) > 1e-3
    assert darker.mean() > 0.5
