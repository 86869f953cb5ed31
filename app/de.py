"""The Mandelbulb distance estimator on the CPU, in numpy; mirrors shaders/de.glsl line by line.

Navigation (DE at the camera, Eq. 5.3) and the tests use it. `de_listing_2_1` is the thesis'
Listing 2.1 verbatim (vectorised), kept as the reference for what was fixed:

1. Far away it is not a lower bound. A point with |p| > bailout breaks out before the first
   iteration (r = |p|, dr = 1) and gets 0.5 log|p| |p|, e.g. 3454 at |p| = 1000, where the origin
   (inside the set) is only 1000 away. Even after one iteration 0.5 r log r / dr exceeds the true
   distance once log r > 2. The fix: beyond `far_radius = min(2 R, bailout)` (R = bound_radius,
   a ball holding the whole set) the DE is |p| - R, an exact lower bound there.
2. At the origin r = 0: acos(0/0) and log(0) * 0 give NaN. The fix: theta = 0 when r = 0 and the
   final r is max(r, tiny), so the origin (inside the set) gets DE < 0: an exact 0 would never
   pass the hit test DE < alpha * t at t = 0, and a ray from the origin would never stop.
3. On the polar axis x = y = 0, atan(0, 0) is undefined in GLSL (NaN on some GPUs). The fix:
   phi = 0 there; z.z / r is clamped to [-1, 1] before acos, which rounding can otherwise leave.
4. With many iterations inside the set dr overflows to +inf; 0 * inf would be NaN, so dr's
   update is guarded to stay finite.
"""

from __future__ import annotations

import numpy as np

from .params import bound_radius

TINY = 1e-30
#: the bounding ball used to skip rays is this much larger than bound_radius (hit shells
#: of thickness alpha * t lie slightly outside the set)
BOUND_MARGIN = 1.05


def radii(power: float, bailout: float) -> dict[str, float]:
    """The DE's derived radii, as shaders/de.glsl and march.glsl take them (uniform name -> value):
    uBoundRadius R holds the set, beyond uFarRadius the DE is |p| - R, uBoundingRadius skips rays."""
    R = bound_radius(power)
    return {"uBoundRadius": R, "uFarRadius": min(2.0 * R, bailout), "uBoundingRadius": R * BOUND_MARGIN}
DR_MAX = 1e30


def de(pos, power=8.0, iterations=10, bailout=2.0, dtype=np.float64):
    """Distance estimate for points `pos` (..., 3): a lower bound on the distance to the bulb."""
    pos = np.asarray(pos, dtype=dtype)
    p = dtype(power)
    r = radii(power, bailout)
    R, far_radius = dtype(r["uBoundRadius"]), r["uFarRadius"]
    r_pos = np.linalg.norm(pos, axis=-1)
    far = r_pos > far_radius

    z = pos.copy()
    dr = np.ones(r_pos.shape, dtype=dtype)
    r = np.zeros(r_pos.shape, dtype=dtype)
    active = ~far
    with np.errstate(all="ignore"):
        for _ in range(iterations):
            r = np.where(active, np.linalg.norm(z, axis=-1), r)
            active &= r <= bailout
            if not active.any():
                break
            safe_r = np.maximum(r, TINY)
            theta = np.where(r > 0, np.arccos(np.clip(z[..., 2] / safe_r, -1, 1)), 0.0)
            on_axis = (z[..., 0] == 0) & (z[..., 1] == 0)
            phi = np.where(on_axis, 0.0, np.arctan2(z[..., 1], z[..., 0]))
            dr_new = np.minimum(np.power(r, p - 1) * p * dr + 1.0, DR_MAX)
            zr = np.power(r, p)
            theta, phi = theta * p, phi * p
            z_new = zr[..., None] * np.stack([np.sin(theta) * np.cos(phi),
                                              np.sin(phi) * np.sin(theta),
                                              np.cos(theta)], axis=-1) + pos
            dr = np.where(active, dr_new, dr).astype(dtype)
            z = np.where(active[..., None], z_new, z).astype(dtype)
        # an orbit that never escaped pairs |z| and dr of the same iterate (Listing 2.1 would use
        # |z| from the top of the last pass); r = 0 (the origin's orbit) becomes TINY so the DE is
        # strictly negative there (inside)
        r = np.where(active, np.linalg.norm(z, axis=-1), r)
        r = np.maximum(r, TINY)
        d = 0.5 * np.log(r) * r / dr
    return np.where(far, r_pos - R, d).astype(dtype)


def de_listing_2_1(pos, power=8.0, iterations=10, bailout=2.0):
    """Listing 2.1 of the thesis, unchanged (vectorised); NaN and over-estimates included."""
    pos = np.asarray(pos, dtype=np.float64)
    z = pos.copy()
    dr = np.ones(pos.shape[:-1])
    r = np.zeros(pos.shape[:-1])
    active = np.ones(pos.shape[:-1], dtype=bool)
    with np.errstate(all="ignore"):
        for _ in range(iterations):
            r = np.where(active, np.linalg.norm(z, axis=-1), r)
            active &= ~(r > bailout)
            theta = np.arccos(z[..., 2] / r)
            phi = np.arctan2(z[..., 1], z[..., 0])
            dr_new = np.power(r, power - 1) * power * dr + 1.0
            zr = np.power(r, power)
            theta, phi = theta * power, phi * power
            z_new = zr[..., None] * np.stack([np.sin(theta) * np.cos(phi),
                                              np.sin(phi) * np.sin(theta),
                                              np.cos(theta)], axis=-1) + pos
            dr = np.where(active, dr_new, dr)
            z = np.where(active[..., None], z_new, z)
        return 0.5 * np.log(r) * r / dr


def march_rays(eye, dirs, params) -> tuple[np.ndarray, np.ndarray]:
    """The classic march (shaders/march.glsl, Eq. 5.4) of rays from `eye` along unit `dirs` (N, 3),
    in float64 on the CPU, from t = 0 to the bounding ball's exit. Returns (depth, steps):
    depth = +inf where the ray missed (left the ball or ran out of steps)."""
    eye = np.asarray(eye, np.float64)
    dirs = np.asarray(dirs, np.float64).reshape(-1, 3)
    p = params
    radius = radii(p.power, p.bailout)["uBoundingRadius"]
    b = dirs @ eye
    disc = b * b - (eye @ eye - radius * radius)
    t_out = np.where(disc >= 0.0, -b + np.sqrt(np.maximum(disc, 0.0)), -1.0)
    active = t_out >= 0.0
    t = np.zeros(len(dirs))
    steps = np.zeros(len(dirs))
    hit = np.zeros(len(dirs), dtype=bool)
    for _ in range(p.steps):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        d = de(eye + t[idx, None] * dirs[idx], p.power, p.iterations, p.bailout)
        steps[idx] += 1
        stop = d < p.alpha * t[idx]
        hit[idx[stop]] = True
        active[idx[stop]] = False
        go = idx[~stop]
        t[go] += d[~stop]
        active[go[t[go] > t_out[go]]] = False
    return np.where(hit, t, np.inf), steps


def march(origin, direction, params):
    """One ray of `march_rays`: (t, steps, hit), t = +inf on a miss."""
    depth, steps = march_rays(origin, np.reshape(direction, (1, 3)), params)
    return float(depth[0]), int(steps[0]), bool(np.isfinite(depth[0]))
