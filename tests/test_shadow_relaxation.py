"""Over-relaxed shadow rays (Renderer(shadow_omega=...), shaders/shadow_march.glsl,
docs/shadow-relaxation.md): fewer DE evaluations in pass 3, the image as the plain shadow rays draw
it but for a few marginal pixels, and no less accurate than them against a dense float64 march of
the same shadow rays with the reference DE of app/reference/march.py (no shared code)."""

import dataclasses

import numpy as np
import pytest

from app.reference.march import reference_de
from app.gpu.renderer import Renderer
from app.model import camera as cam
from app.model.params import load_scene

OMEGA = 1.5


def thesis_scene(name, size):
    s = load_scene(name)
    return dataclasses.replace(s, width=size, height=size, method="accel", shadows=True, look=None,
                               params=dataclasses.replace(s.params, block=3))


def frame(ctx, scene, **kw):
    r = Renderer(ctx, scene.width, scene.height, count_de_evaluations=True, **kw)
    try:
        r.render(scene)
        return r.read()
    finally:
        r.release()


def reference_shadowed(scene, depth, hit, max_steps=6000):
    """Per hit pixel: (light 0 blocked, the pixel faces the light, the march decided), marching the
    shadow ray from 2 alpha t off the surface with steps of a quarter of the reference DE (so that
    the hit test DE < shadow alpha x distance is sampled densely) and no step budget to speak of."""
    p, c = scene.params, scene.camera
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, scene.width, scene.height)[hit]
    t = depth[hit].astype(np.float64)
    P = np.asarray(c.eye, np.float64) + t[:, None] * dirs
    e = (t * cam.pixel_angle(c.fov, scene.height))[:, None]
    grad = np.stack([reference_de(P + e * axis, p.power, p.iterations) - reference_de(P - e * axis, p.power, p.iterations)
                     for axis in np.eye(3)], axis=-1)
    n = grad / np.linalg.norm(grad, axis=-1, keepdims=True)
    to_light = np.asarray(scene.lights[0].position, np.float64) - P
    distance = np.linalg.norm(to_light, axis=-1)
    d_ = to_light / distance[:, None]
    origin = P + n * (2.0 * p.alpha * t)[:, None]
    facing = (n * d_).sum(-1) > 0.1
    blocked, active, s = np.zeros(len(t), bool), facing.copy(), np.zeros(len(t))
    for _ in range(max_steps):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        q = origin[idx] + s[idx, None] * d_[idx]
        d = reference_de(q, p.power, p.iterations)
        stop = d < p.shadow_alpha * s[idx]
        blocked[idx[stop]] = True
        active[idx[stop]] = False
        go = idx[~stop]
        s[go] += 0.25 * np.maximum(d[~stop], 1e-7)
        active[go[(s[go] > distance[go]) | (np.linalg.norm(q[~stop], axis=-1) > 2.5)]] = False
    return blocked, facing, ~active


@pytest.mark.parametrize("name", ["front", "broccolis", "cave", "back"])
def test_relaxed_shadow_rays_cost_less_and_keep_the_image(gl_context, name):
    s = thesis_scene(name, 64)
    plain, relaxed = frame(gl_context, s), frame(gl_context, s, shadow_omega=OMEGA)
    assert np.array_equal(plain.hit, relaxed.hit) and np.array_equal(plain.depth, relaxed.depth)   # pass 2 as it was
    assert relaxed.de_evaluations["pass3"] <= 0.85 * plain.de_evaluations["pass3"]   # 22-25 % fewer at 240 x 240
    lum = lambda f: f.color[..., :3].sum(axis=-1)[plain.hit]
    changed = np.abs(lum(relaxed) - lum(plain)) > 1e-4
    assert changed.mean() <= 0.005        # 0.08-0.24 % of hit pixels at 240 x 240


@pytest.mark.parametrize("name", ["front", "cave"])
def test_relaxed_shadow_rays_are_as_accurate_as_plain_ones(gl_context, name):
    """Against the dense float64 march, the relaxed rays' shadows are wrong on no more pixels than
    the plain rays' (up to half a percentage point of the pixels facing the light)."""
    s = thesis_scene(name, 40)
    plain, relaxed = frame(gl_context, s), frame(gl_context, s, shadow_omega=OMEGA)
    unshadowed = frame(gl_context, dataclasses.replace(s, shadows=False))
    blocked, facing, decided = reference_shadowed(s, plain.depth, plain.hit)
    lum = lambda f: f.color[..., :3].sum(axis=-1)[plain.hit]
    # where the step-count AO blacks a pixel out (a view ray out of steps) no shadow can show
    compared = facing & decided & (lum(unshadowed) > 0.02)
    assert compared.sum() > 500
    wrong = {k: ((lum(f) < lum(unshadowed) - 1e-3) != blocked)[compared].mean()
             for k, f in (("plain", plain), ("relaxed", relaxed))}
    assert wrong["relaxed"] <= wrong["plain"] + 0.005, wrong


def test_relaxation_is_checked(gl_context):
    with pytest.raises(ValueError):
        Renderer(gl_context, 8, 8, shadow_omega=2.5)


@pytest.mark.parametrize("relaxed", [{"shadow_omega": OMEGA}, {"relaxation": "keinert"}])
def test_bundles_on_relaxed_shadow_rays_light_nothing(gl_context, relaxed):
    """A relaxed march that leaves its interval returns with t past its end, as the plain march does,
    so that shade.glsl goes on to the bundle's jump; a march that stopped short of the end would be
    taken for a miss there and leave the ray lit (cave at 160 x 160: 53-57 pixels)."""
    s = thesis_scene("cave", 160)
    alone = frame(gl_context, s, **relaxed)
    bundled = frame(gl_context, s, shadow_bundles=True, **relaxed)
    lum = lambda f: f.color[..., :3].sum(axis=-1)[alone.hit]
    assert (lum(bundled) > lum(alone) + 1e-4).mean() <= 0.0005
