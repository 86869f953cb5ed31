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
DR_MAX = 1e30


def de(pos, power=8.0, iterations=10, bailout=2.0, dtype=np.float64):
    """Distance estimate for points `pos` (..., 3): a lower bound on the distance to the bulb."""
    pos = np.asarray(pos, dtype=dtype)
    p = dtype(power)
    R = dtype(bound_radius(power))
    far_radius = min(2.0 * R, bailout)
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
        # as in Listing 2.1, r is the length measured at the top of the last pass; r = 0 (the
        # origin's orbit) becomes TINY so the DE is strictly negative there (inside)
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


def bounding_interval(origin, direction, power):
    """(t_in, t_out) of the ray inside the bounding ball (radius BOUND_MARGIN * R), or None."""
    R = bound_radius(power) * BOUND_MARGIN
    b = float(np.dot(origin, direction))
    c = float(np.dot(origin, origin)) - R * R
    disc = b * b - c
    if disc < 0:
        return None
    s = np.sqrt(disc)
    if -b + s < 0:
        return None
    return max(0.0, -b - s), -b + s


def march(origin, direction, params, t_start=0.0, steps_start=0):
    """Reference CPU ray march of one ray (Eq. 5.4), the same loop as shaders/march.glsl.

    Returns (t, steps, hit). A ray that leaves the bounding ball or runs out of steps misses.
    """
    origin = np.asarray(origin, dtype=np.float64)
    direction = np.asarray(direction, dtype=np.float64)
    interval = bounding_interval(origin, direction, params.power)
    if interval is None:
        return np.inf, 0, False
    t, steps = float(t_start), int(steps_start)
    while steps < params.steps:
        d = float(de(origin + t * direction, params.power, params.iterations, params.bailout))
        steps += 1
        if d < params.alpha * t:
            return t, steps, True
        t += d
        if t > interval[1]:
            break
    return t, steps, False
