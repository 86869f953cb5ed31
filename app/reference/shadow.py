"""An independent expectation of light 1's hard shadow: a float64 march on the CPU from a hit point
toward the light, sharing none of the renderer's code (not its normal, its bounding ball, its step
budget or its DE; the DE is app/reference/march.py's `reference_de`).

A shadow ray, as the renderer defines it (shaders/shade.glsl): from the hit point p at distance t
from the eye, with unit shading normal n, it starts at o = p + 2 alpha t n (alpha: the view rays'
hit threshold per unit distance) and goes toward the light; it is blocked where the DE falls below
shadow_alpha s, s the distance from o (Eq. 5.4 with the shadow rays' alpha).

`shadow_origins` recomputes n here, by the renderer's rule but in float64 and with `reference_de`:
the forward difference of the DE over a pixel's footprint at t.

`reference_shadow` steps the DE, never more than half the distance to the origin (the set lies in
|c| <= 2, as in reference_march), and ends a ray, lit, where it has passed the light or left the
ball of radius `FAR_RADIUS` about the origin moving outward: at a point p outside it the power-8
set's DE exceeds shadow_alpha (|p| + 2), more than shadow_alpha s for a ray from within |c| <= 2
(checked by tests/reference/test_shadow.py). A ray
still marching after `max_steps` is undecided; a comparison leaves it out.
"""

from __future__ import annotations

import numpy as np

from app.reference.march import reference_de

#: a shadow ray that leaves this ball about the origin cannot be blocked any more
FAR_RADIUS = 2.0
#: steps before a shadow ray counts as undecided
SHADOW_MAX_STEPS = 5000


def shading_normals(points, depth, pixel_angle: float, power: float, iterations: int) -> np.ndarray:
    """Unit normals at hit points (N, 3): the forward difference of the DE over the footprint
    e = depth x pixel_angle (the renderer's rule, in float64)."""
    p = np.asarray(points, np.float64)
    e = (np.asarray(depth, np.float64) * pixel_angle)[:, None]
    d0 = reference_de(p, power, iterations)
    grad = np.stack([reference_de(p + e * axis, power, iterations) - d0 for axis in np.eye(3)], axis=-1)
    return grad / np.linalg.norm(grad, axis=-1, keepdims=True)


def shadow_origins(points, depth, normals, alpha: float) -> np.ndarray:
    """The shadow rays' origins p + 2 alpha t n."""
    return np.asarray(points, np.float64) + np.asarray(normals) * (2.0 * alpha * np.asarray(depth))[:, None]


def reference_shadow(origins, light, power: float, iterations: int, shadow_alpha: float,
                     max_steps: int = SHADOW_MAX_STEPS) -> tuple[np.ndarray, np.ndarray]:
    """March from `origins` (N, 3) toward the point light `light`. Returns (blocked, decided)."""
    o = np.asarray(origins, np.float64)
    light = np.asarray(light, np.float64)
    to_light = light - o
    s_end = np.linalg.norm(to_light, axis=-1)
    dirs = to_light / s_end[:, None]
    n = len(o)
    s = np.zeros(n)
    blocked = np.zeros(n, bool)
    active = np.ones(n, bool)
    for _ in range(max_steps):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        p = o[idx] + s[idx, None] * dirs[idx]
        d = reference_de(p, power, iterations)
        hit = d < shadow_alpha * s[idx]
        blocked[idx[hit]] = True
        active[idx[hit]] = False
        go = idx[~hit]
        s[go] += np.minimum(d[~hit], 0.5 * np.linalg.norm(p[~hit], axis=-1))
        q = o[go] + s[go, None] * dirs[go]
        left = (s[go] > s_end[go]) | ((np.linalg.norm(q, axis=-1) > FAR_RADIUS) & ((q * dirs[go]).sum(-1) > 0))
        active[go[left]] = False
    return blocked, ~active
