"""The penumbra term of shaders/soft_shadow.glsl, Quilez's k d / t, and his improved variant, checked
in float64 on the CPU (app/reference/de.py's DE) for light 1's shadow rays from the front view's surface.

The penumbra the technique approximates is min over the ray of k DE(p(t)) / t: the narrowest DE
cone seen from the shaded point. The reference takes that minimum densely (t in steps of 1e-3 up
to the march's end); the classic term takes it at the march's points only, the improved one at
the estimated closest approach between consecutive DE spheres (the radius of their intersection
circle, a lower bound of the free distance there, which the DE itself also is). The shader ships the
term that is closer; docs/stills.md gives the numbers."""

import numpy as np

from app.model import camera as cam
from app.reference.de import de, march_rays
from app.model.params import RenderParams, load_scene

K = 8.0


def shadow_rays(n_side=40):
    scene = load_scene("front")
    c, p = scene.camera, RenderParams()
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, n_side, n_side).reshape(-1, 3)
    depth, _ = march_rays(c.eye, dirs, p)
    hit = np.isfinite(depth)
    points = np.asarray(c.eye) + depth[hit, None] * dirs[hit]
    light = np.asarray(scene.lights[0].position)
    to_light = light - points
    dist = np.linalg.norm(to_light, axis=-1)
    # leave the surface along the light direction by a little (the shader steps along the normal)
    return points + 2e-3 * to_light / dist[:, None], to_light / dist[:, None], np.minimum(dist, 4.0)


def penumbras(origin, direction, t_end, alpha=0.05, steps=50):
    """(classic, improved, dense) unclamped penumbra terms of one ray; None if the ray hits."""
    classic = improved = np.inf
    previous, t = 1e20, 0.0
    for _ in range(steps):
        d = float(de(origin + t * direction))
        if d < alpha * t:
            return None
        if t > 0:
            classic = min(classic, K * d / t)
        y = d * d / (2.0 * previous)
        improved = min(improved, K * np.sqrt(d * d - y * y) / max(t - y, 1e-6) if y < d else K * d / max(t, 1e-6))
        previous, t = d, t + d
        if t > t_end:
            break
    ts = np.arange(1e-3, min(t, t_end), 1e-3)
    dense = float(np.min(K * de(origin + ts[:, None] * direction) / ts))
    return min(classic, 1.0), min(improved, 1.0), min(dense, 1.0)


def test_the_shipped_penumbra_is_the_closer_one():
    origins, dirs, ends = shadow_rays()
    rows = [r for r in (penumbras(o, d, e) for o, d, e in zip(origins, dirs, ends)) if r is not None]
    classic, improved, dense = np.array(rows).T
    penumbral = dense < 0.999          # rays that pass near the bulb
    assert penumbral.sum() > 50
    err_classic = np.abs(classic - dense)[penumbral]
    err_improved = np.abs(improved - dense)[penumbral]
    # the classic term sees the march's points only, so it can only miss darkness between them
    # (up to the dense grid's own resolution); the improved one darkens below the dense minimum
    assert np.all(classic[penumbral] >= dense[penumbral] - 0.01)
    assert np.mean(improved[penumbral] < dense[penumbral] - 0.01) > 0.5
    assert err_classic.mean() < 0.01 and err_classic.mean() < 0.5 * err_improved.mean(), \
        (err_classic.mean(), err_improved.mean())
