"""The Mandelbox (Tom Lowe, 2010) on the CPU in float64: mirrors shaders/fractals/mandelbox.glsl
line by line, so that tests can check the shader's DE against it and the viewer can navigate by it.

z -> s * sphereFold(boxFold(z)) + c with scale s = SCALE (2), the box fold at 1 (each coordinate
reflected back into [-1, 1]) and the sphere fold of minimum radius MIN_RADIUS (0.5) and fixed
radius 1 (inside the minimum radius z is scaled by 1 / MIN_RADIUS^2, between it and 1 inverted in
the unit sphere). The distance estimate is the usual one for it (after Rrrola): the running
derivative w (dz/dc's scale, w -> w |s| fold + 1) and DE = (|z| - |s - 1|) / w - |s|^(1 - n).

For s > 1 the set lies in the cube [-B, B]^3 with B = 2 (s + 1) / (s - 1) (6 for s = 2): past it
the box fold leaves |z| growing by at least s - 1 each step. So R = B sqrt(3) bounds it, and
beyond the far radius (R x BOUND_MARGIN, the bounding ball of march.glsl) the DE is |p| - R, an
exact lower bound that the bounding skip and the riders can trust.
"""

from __future__ import annotations

import math

import numpy as np

from app.reference.de import BOUND_MARGIN, HIT_BOUND_RATIO

SCALE = 2.0
MIN_RADIUS = 0.5
#: half the side of the cube that holds the set: 2 (s + 1) / (s - 1)
CUBE_HALF_SIDE = 2.0 * (SCALE + 1.0) / (SCALE - 1.0)
BOUND_RADIUS = CUBE_HALF_SIDE * math.sqrt(3.0)


def radii() -> dict[str, float]:
    """The uniforms of shaders/fractals/mandelbox.glsl and march.glsl's bounding ball."""
    far = BOUND_RADIUS * BOUND_MARGIN
    return {"uBoundRadius": BOUND_RADIUS, "uFarRadius": far, "uBoundingRadius": far,
            "uHitBoundRatio": HIT_BOUND_RATIO}


def de(pos, iterations: int = 10) -> np.ndarray:
    """Distance estimate for points `pos` (..., 3)."""
    pos = np.asarray(pos, dtype=np.float64)
    r_pos = np.linalg.norm(pos, axis=-1)
    mr2 = MIN_RADIUS * MIN_RADIUS
    scale = np.array([SCALE, SCALE, SCALE, abs(SCALE)]) / mr2
    p = np.concatenate([pos, np.ones(pos.shape[:-1] + (1,))], axis=-1)
    c = p.copy()
    for _ in range(iterations):
        p[..., :3] = np.clip(p[..., :3], -1.0, 1.0) * 2.0 - p[..., :3]          # box fold
        r2 = np.maximum(np.sum(p[..., :3] ** 2, axis=-1), 1e-30)
        p *= np.clip(np.maximum(mr2 / r2, mr2), 0.0, 1.0)[..., None]            # sphere fold
        p = p * scale + c
    d = (np.linalg.norm(p[..., :3], axis=-1) - abs(SCALE - 1.0)) / p[..., 3] - abs(SCALE) ** (1 - iterations)
    return np.where(r_pos > radii()["uFarRadius"], r_pos - BOUND_RADIUS, d)
