"""The Mandelbulb distance estimator on the CPU, in numpy; mirrors shaders/fractals/mandelbulb.glsl
line by line.

Navigation (DE at the camera, Eq. 5.3) and the tests use it. `de_listing_2_1` is the thesis'
Listing 2.1 verbatim (vectorised), kept as the reference for what was fixed:

1. Far away it is not a lower bound. A point with |p| > bailout breaks out before the first
   iteration (r = |p|, dr = 1) and gets 0.5 log|p| |p|, e.g. 3454 at |p| = 1000, where the origin
   (inside the set) is only 1000 away. Even after one iteration 0.5 r log r / dr exceeds the true
   distance once log r > 2. The fix: beyond the far radius F (`far_radius`) the DE is |p| - R
   (R = bound_radius, a ball holding the whole set), a lower bound, and inside F every point
   iterates at least once (`escape_radius`, at least F). F is the bailout clamped to
   [1.5 R, 2 R]. It must lie strictly above R: with F = min(2 R, bailout), power 2 and bailout 2
   gave F = R = 2, |p| - R went to 0 on the ball |p| = 2 itself, and every ray stopped there (a
   sphere of radius 2 instead of the bulb). docs/de-far-field.md derives the rule.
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

from app.model.parameters import bound_radius

TINY = 1e-30
#: the bounding ball used to skip rays is this much larger than bound_radius (hit shells
#: of thickness alpha * t lie slightly outside the set)
BOUND_MARGIN = 1.05
#: the far radius is at least this times R, so that |p| - R >= dist / 3 beyond it
#: (docs/de-far-field.md); up to 1.81 it leaves power 8, bailout 2 (the scenes) as they were
FAR_RADIUS_MIN_FACTOR = 1.5
#: outside the bounding ball (|p| > BOUND_MARGIN R) the DE is at least this times |p| - R: exactly 1
#: in the far field; the near-field formula's least ratio, over powers 2 .. 16, bailouts 2 .. 64 and
#: iterations 1 .. 64, is 0.53 (at power 2, |p| = 1.05 R; tests/reference/test_de.py); the bounding ball of
#: the hit region (shaders/march.glsl, docs/de-far-field.md) rests on it
HIT_BOUND_RATIO = 0.4


def far_radius(power: float, bailout: float) -> float:
    """F: beyond it the DE is |p| - R. The bailout clamped to [1.5 R, 2 R] (docs/de-far-field.md)."""
    R = bound_radius(power)
    return min(max(bailout, FAR_RADIUS_MIN_FACTOR * R), 2.0 * R)


def escape_radius(power: float, bailout: float) -> float:
    """The escape radius of the DE's iteration: the bailout, raised to the far radius so that every
    point inside it iterates at least once (beyond the bailout Listing 2.1 returns 0.5 |p| log |p|
    uniterated, an estimate of nothing), and capped at 10^(18 / p) so that |z|^p stays below 1e18
    and float32's length() of the next iterate (|z|^2 up to 1e36 < 3.4e38) does not overflow to inf
    (an infinite DE: the ray jumps past the bulb; bailout 64 lost most of the bulb from power 11 up)."""
    return min(max(bailout, far_radius(power, bailout)), 10.0 ** (18.0 / power))


def radii(power: float, bailout: float) -> dict[str, float]:
    """The DE's derived radii, as shaders/fractals/mandelbulb.glsl and march.glsl take them (uniform name -> value):
    uBoundRadius R holds the set, beyond uFarRadius the DE is |p| - R, the iteration escapes at
    uEscapeRadius, uBoundingRadius skips rays (with uHitBoundRatio: march.glsl's hit region)."""
    R = bound_radius(power)
    return {"uBoundRadius": R, "uFarRadius": far_radius(power, bailout),
            "uEscapeRadius": escape_radius(power, bailout), "uBoundingRadius": R * BOUND_MARGIN,
            "uHitBoundRatio": HIT_BOUND_RATIO}


def hit_region_radius(power: float, alpha: float, origin) -> float:
    """shaders/march.glsl's hitRegionRadius: a ball about the origin that holds every point where a
    ray from `origin` can pass the hit test DE < alpha t (docs/de-far-field.md)."""
    R = bound_radius(power)
    a = alpha / HIT_BOUND_RATIO
    if a >= 0.999:
        return 1000.0 * R * BOUND_MARGIN
    radius = 1.001 * (R + a * float(np.linalg.norm(origin))) / (1.0 - a)
    return min(max(radius, R * BOUND_MARGIN), 1000.0 * R * BOUND_MARGIN)


DR_MAX = 1e30


def de(pos, power=8.0, iterations=10, bailout=2.0, dtype=np.float64):
    """Distance estimate for points `pos` (..., 3): a lower bound on the distance to the bulb."""
    pos = np.asarray(pos, dtype=dtype)
    p = dtype(power)
    r = radii(power, bailout)
    R, escape = dtype(r["uBoundRadius"]), r["uEscapeRadius"]
    r_pos = np.linalg.norm(pos, axis=-1)
    far = r_pos > r["uFarRadius"]

    z = pos.copy()
    dr = np.ones(r_pos.shape, dtype=dtype)
    r = np.zeros(r_pos.shape, dtype=dtype)
    active = ~far
    with np.errstate(all="ignore"):
        for _ in range(iterations):
            r = np.where(active, np.linalg.norm(z, axis=-1), r)
            active &= r <= escape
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
    in float64 on the CPU, from t = 0 to the exit of the hit region's ball. Returns (depth, steps):
    depth = +inf where the ray missed (left the ball or ran out of steps)."""
    eye = np.asarray(eye, np.float64)
    dirs = np.asarray(dirs, np.float64).reshape(-1, 3)
    p = params
    radius = hit_region_radius(p.power, p.alpha, eye)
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
