"""An independent expectation of light 1's hard shadow: a float64 march on the CPU from a hit point
toward the light, sharing none of the renderer's code (not its normal, its bounding ball, its step
budget or its DE; the DE is app/reference/march.py's `reference_de`).

A shadow ray, as the renderer defines it (shaders/shade.glsl): from the hit point p at distance t
from the eye, with unit shading normal n, it starts at o = p + 2 alpha t n (alpha: the view rays'
hit threshold per unit distance) and goes toward the light; it is blocked where the DE falls below
shadow_alpha s, s the distance from o (Eq. 5.4 with the shadow rays' alpha).

`shadow_origins` recomputes n here, by the renderer's rule but in float64 and with `reference_de`:
the forward difference of the DE over a pixel's footprint at t.

`reference_shadow` is app/reference/march.py's march with the shadow rays' alpha, from each
origin toward the light (steps of the DE, never more than half the distance to the origin), and
ends a ray, lit, where it has passed the light or left the ball of radius `FAR_RADIUS` about the
origin: at a point p outside it the power-8 set's DE exceeds shadow_alpha (|p| + 2), more than
shadow_alpha s for a ray from within |c| <= 2 (checked by tests/reference/test_shadow.py). A ray
still marching after `max_steps` is undecided; a comparison leaves it out.
"""

from __future__ import annotations

import numpy as np

from app.reference.march import reference_de, reference_march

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
    """March from `origins` (N, 3) toward the point light `light` (reference_march, with the shadow
    rays' alpha), each ray until it passes the light or leaves the ball of FAR_RADIUS. Returns
    (blocked, decided)."""
    o = np.asarray(origins, np.float64)
    to_light = np.asarray(light, np.float64) - o
    s_light = np.linalg.norm(to_light, axis=-1)
    dirs = to_light / s_light[:, None]
    b = (o * dirs).sum(-1)
    leaves = -b + np.sqrt(np.maximum(b * b - ((o * o).sum(-1) - FAR_RADIUS ** 2), 0.0))
    depth, decided = reference_march(o, dirs, power, iterations, shadow_alpha, max_steps,
                                     t_end=np.minimum(s_light, leaves))
    return np.isfinite(depth), decided
