"""An independent expectation of where the bulb is: a float64 march on the CPU that shares none of
the renderer's bound logic (no far-field rule |p| - R, no far radius, no bounding ball, not the
scene's bailout). The stress run (app/measure/stress.py) and the tests compare the GPU's hit mask with it.

The distance estimate (`reference_de`) is Listing 2.1's formula 0.5 ln(r) r / dr, written anew: a
plain escape-time loop of the scene's iteration count with a large escape radius
(`ESCAPE_RADIUS`, where the formula is accurate, rather than the scene's bailout of 2 .. 64), the
polar angles from atan2 (finite at the origin and on the polar axis without special cases), and
|z| and dr of the same iterate. A point whose last iterate has |z| <= 1 (or dr overflowed) is
inside: its estimate is <= 0 and every ray hits it.

The march (`reference_march`) starts every pixel's ray at the eye and steps min(DE, |p| / 2):
far from the set the formula grows like 0.5 |p| ln |p| and passes the distance to the origin, a
point of the set, once |p| > e^2; half the distance to the origin keeps such steps short of the
set there (the set lies within |c| <= 2 for every power >= 2, so at |p| >= 4 the set is at least
|p| - 2 >= |p| / 2 away), and near the set the cap never binds. A ray hits where DE < alpha t
(Eq. 5.4) and ends, missed, once t > 4 (|eye| + 4): from there on |p| >= 3 |eye| + 12, the estimate
is more than |p| > alpha t, and it cannot hit again. A ray still marching after
`REFERENCE_MAX_STEPS` steps is undecided: the comparison leaves it out.

It is coarse on purpose (float64, no acceleration, ~1 s for 48 x 48 pixels): it answers "is the
bulb where the renderer draws it", not "to the last ulp" (app/reference/precision.py does that).
"""

from __future__ import annotations

import numpy as np

from app.model import camera as cam

#: escape radius of the reference iteration; large, so that 0.5 ln(r) r / dr is close to the distance
ESCAPE_RADIUS = 1e4
#: steps of the reference march before a ray counts as undecided
REFERENCE_MAX_STEPS = 3000


def reference_de(pos, power: float, iterations: int) -> np.ndarray:
    """0.5 ln|z_n| |z_n| / |dz_n/dc| at the first iterate n <= iterations with |z_n| > ESCAPE_RADIUS
    (or n = iterations), for points `pos` (..., 3); <= 0 inside the set."""
    c = np.asarray(pos, np.float64)
    z = c.copy()
    dr = np.ones(c.shape[:-1])
    with np.errstate(all="ignore"):     # r ** p under/overflows inside and near the escape radius
        for _ in range(iterations):
            r = np.linalg.norm(z, axis=-1)
            going = r <= ESCAPE_RADIUS
            if not going.any():
                break
            theta = np.arctan2(np.hypot(z[..., 0], z[..., 1]), z[..., 2]) * power
            phi = np.arctan2(z[..., 1], z[..., 0]) * power
            zp = (r ** power)[..., None] * np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                                                     np.cos(theta)], axis=-1)
            dr = np.where(going, power * r ** (power - 1.0) * dr + 1.0, dr)
            z = np.where(going[..., None], zp + c, z)
        r = np.linalg.norm(z, axis=-1)
        d = 0.5 * np.log(r) * r / dr
    # r = 0 (the origin's orbit) and dr = inf (an orbit that stays bounded for many iterations) are
    # inside; 0 * log 0 and x / inf would give NaN or -0 there
    inside = (r == 0.0) | ~np.isfinite(dr)
    return np.where(inside, 0.0, d)


def reference_march(eye, dirs, power: float, iterations: int, alpha: float,
                    max_steps: int = REFERENCE_MAX_STEPS, t_end=None, visit=None) -> tuple[np.ndarray, np.ndarray]:
    """March rays from `eye` (one point, or one per ray) along unit `dirs` (..., 3) until t passes
    `t_end` (one for all rays or one per ray; by default where no ray from the eye can hit any more,
    4 (|eye| + 4)). Returns (depth, decided): depth = t of the hit, +inf on a miss; decided = False
    where the ray ran out of max_steps. `visit(rays, t, d)`, if given, sees every DE evaluation of a
    step before its hit test: the flat indices of the rays still marching, their t and their DE
    (app/reference/shadow_reuse.py records the steps with it)."""
    dirs = np.asarray(dirs, np.float64)
    shape = dirs.shape[:-1]
    dirs = dirs.reshape(-1, 3)
    origins = np.broadcast_to(np.asarray(eye, np.float64), shape + (3,)).reshape(-1, 3)
    n = len(dirs)
    t = np.zeros(n)
    depth = np.full(n, np.inf)
    active = np.ones(n, bool)
    if t_end is None:
        t_end = 4.0 * (float(np.linalg.norm(origins, axis=-1).max(initial=0.0)) + 4.0)
    t_end = np.broadcast_to(np.asarray(t_end, np.float64), shape).reshape(-1)
    for _ in range(max_steps):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        p = origins[idx] + t[idx, None] * dirs[idx]
        d = reference_de(p, power, iterations)
        if visit is not None:
            visit(idx, t[idx], d)
        hit = (d < alpha * t[idx]) | (d <= 0.0)
        depth[idx[hit]] = t[idx[hit]]
        active[idx[hit]] = False
        go = idx[~hit]
        t[go] += np.minimum(d[~hit], 0.5 * np.linalg.norm(p[~hit], axis=-1))
        active[go[t[go] > t_end[go]]] = False
    return depth.reshape(shape), (~active).reshape(shape)


def reference_frame(scene, i=None, j=None) -> tuple[np.ndarray, np.ndarray]:
    """`reference_march` of a scene's pixel rays (i, j) (all pixels by default): (depth, decided)."""
    c, p = scene.camera, scene.params
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, scene.width, scene.height, i, j)
    return reference_march(c.eye, dirs, p.power, p.iterations, p.alpha)


def mask_disagreement(gpu_depth, gpu_steps, max_steps: int, ref_depth, ref_decided) -> tuple[float, int]:
    """(% of compared pixels hit in one and missed in the other, pixels compared). Left out: rays
    the reference left undecided, and GPU rays that ran out of the scene's steps (what a ray out of
    steps shows is the renderer's rule, --exhausted, not where the bulb is)."""
    gpu_hit = np.isfinite(gpu_depth)
    compared = ref_decided & (np.asarray(gpu_steps) < max_steps)
    n = int(compared.sum())
    if n == 0:
        return 0.0, 0
    return 100.0 * float(np.mean((gpu_hit != np.isfinite(ref_depth))[compared])), n
