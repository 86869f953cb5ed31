"""The riding test of the thesis' acceleration (chapter 4), derived anew; mirrors shaders/riding.glsl.

Geometry. Put the eye at the origin and the primary ray on the +x axis. The march evaluates
balls B_j = ball(centre t_j on the axis, radius r_j = DE there), t_{j+1} = t_j + r_j. Every
point of every ball is outside the fractal (the DE is a lower bound). A secondary ray from
the eye at angle theta to the axis lies in one meridian half-plane, where it is the line
h = x tan(theta) (h: distance from the axis); by rotational symmetry 2-D is exact.

Neck between B_{j-1} = (t', r') and B_j = (t, r), d = t - t' > 0. Subtracting the two sphere
equations (x - t')^2 + h^2 = r'^2 and (x - t)^2 + h^2 = r^2 gives the radical plane
    x_n = t' + a,   a = (d^2 + r'^2 - r^2) / (2 d)
and on it the circle of radius h_n with h_n^2 = r'^2 - a^2. Writing m = r' - a =
(r^2 - (d - r')^2) / (2 d) (no cancellation), h_n^2 = m (2 r' - m). With d = r' (a full step)
this is x_n = t - r^2 / (2 r') (the thesis' Eq. 4.3) and h_n = r sqrt(1 - r^2 / (4 r'^2)),
a length, where the thesis' Eq. 4.4, sqrt(r^2 - 0.5 r^2 / r'), adds a length^2 to a length.

Riding rule. The disc bounded by the neck circle lies in both balls (both are convex), and the
part of B_{j-1} on B_j's side of the radical plane lies in B_j (the power of a point with
respect to the two spheres differs by a linear function of x). So a secondary ray that is
inside B_{j-1} stays inside the union through B_j iff it crosses the radical plane inside the
disc: x_n sin(theta) <= h_n cos(theta). If B_{j-1} lies inside B_j (m >= 2 r') it passes; if
the balls do not properly intersect (m <= 0) it fails. The eye is the centre of B_0. By
induction a ray that passed necks 1..k is inside the union up to where it leaves B_k, at
    s_far = t_k cos(theta) + sqrt(r_k^2 - t_k^2 sin^2(theta))     (ray parameter)
which is its riding distance. s_far and the neck test are monotone in theta, so the worst-
placed ray of a ring (largest theta) gives a riding distance that is safe for the whole ring.

The ring's record stores (riding distance, step count k + 1): the state of a march that has
used k + 1 DE evaluations. Ring 0 (the primary ray itself) stores the state before its last
DE evaluation instead, so that pass 2 repeats that one evaluation and ends exactly as
`classic` does.
"""

from __future__ import annotations

import numpy as np

#: theta is enlarged by this factor before the test: sin(theta) is computed in float32 on the GPU,
#: with a relative error of a few 1e-7; this margin keeps the test conservative.
THETA_SAFETY = 1.0 + 1e-3


def ring_count(block: int) -> int:
    return {3: 3, 5: 6}[block]


#: Figure 5.2: the ring index of a pixel at offset (dx, dy) from the block's centre depends only
#: on dx^2 + dy^2 (0, 1, 2, 4, 5, 8 -> rings 0..5).
RING_OF_SQUARED_OFFSET = {0: 0, 1: 1, 2: 2, 4: 3, 5: 4, 8: 5}


def ring_index(dx, dy) -> int:
    return RING_OF_SQUARED_OFFSET[dx * dx + dy * dy]


def ring_layout(block: int) -> np.ndarray:
    """Figure 5.2 as an array (block x block) of ring indices."""
    h = block // 2
    return np.array([[ring_index(dx, dy) for dx in range(-h, h + 1)] for dy in range(-h, h + 1)])


def neck_passes(t_prev, r_prev, t_cur, r_cur, sin_theta, cos_theta):
    """Whether a secondary ray inside ball (t_prev, r_prev) stays in the union through (t_cur, r_cur)."""
    d = t_cur - t_prev
    m = (r_cur * r_cur - (d - r_prev) ** 2) / (2.0 * d)   # r_prev - a
    if m >= 2.0 * r_prev:        # ball j-1 lies inside ball j
        return True
    if m <= 0.0:                 # no proper intersection: ball j adds nothing reachable
        return False
    h_n = np.sqrt(m * (2.0 * r_prev - m))
    x_n = t_prev + r_prev - m
    return x_n * sin_theta <= h_n * cos_theta


def far_exit(t, r, sin_theta, cos_theta):
    """Ray parameter at which a secondary ray at angle theta leaves ball (t, r); -inf if it misses."""
    disc = r * r - (t * sin_theta) ** 2
    if disc < 0.0:
        return -np.inf
    return t * cos_theta + np.sqrt(disc)


def riding_distance(ts, rs, sin_theta, cos_theta):
    """(riding distance, steps) of a secondary ray along a primary ray's balls (ts[j], rs[j]).

    ts[0] must be 0 (the march starts at the eye). Same loop as pass 1 in shaders/accel_pass1.comp.
    """
    if rs[0] <= 0.0:           # the eye is inside the set: nothing to ride in
        return 0.0, 0
    s = far_exit(ts[0], rs[0], sin_theta, cos_theta)
    steps = 1
    for j in range(1, len(ts)):
        if rs[j] <= 0.0:
            break
        if not neck_passes(ts[j - 1], rs[j - 1], ts[j], rs[j], sin_theta, cos_theta):
            break
        s_j = far_exit(ts[j], rs[j], sin_theta, cos_theta)
        if s_j > s:       # every passed ball's exit is safe; keep the farthest
            s, steps = s_j, j + 1
    return s, steps


def thesis_riding_distance(ts, rs, k):
    """The thesis' rule (Eq. 4.1-4.5) as printed, for comparison: ride to t_n while k t_si < r_si."""
    t_ride = ts[0]
    for n in range(1, len(ts)):
        t_si = ts[n] - 0.5 * rs[n] ** 2 / rs[n - 1]
        r_si2 = rs[n] ** 2 - 0.5 * rs[n] ** 2 / rs[n - 1]
        if r_si2 <= 0 or not (k * t_si < np.sqrt(r_si2)):
            break
        t_ride = ts[n]
    return t_ride


def inside_union(points_x, points_h, ts, rs, rel_tol=1e-9):
    """For 2-D points (x, h), whether each lies in at least one ball (ts[j], rs[j])."""
    px = np.asarray(points_x)[:, None]
    ph = np.asarray(points_h)[:, None]
    d2 = (px - np.asarray(ts)[None, :]) ** 2 + ph ** 2
    r = np.asarray(rs)[None, :]
    return np.any(d2 <= (r * (1.0 + rel_tol)) ** 2, axis=1)


def sin_theta_between(centre_xy, delta_xy):
    """sin of the angle between the rays through image-plane points v_p = (x, y, 1) and v_p + delta.

    In the camera basis (r, u, f) a pixel's unnormalised direction is (x, y, 1); the cross product
    v_p x delta = (-dy, dx, x dy - y dx) needs no subtraction of nearly equal numbers, so sin(theta)
    keeps float32's relative precision even for neighbours 1e-4 rad apart.
    """
    x, y = centre_xy
    dx, dy = delta_xy
    cross = np.array([-dy, dx, x * dy - y * dx])
    vp = np.array([x, y, 1.0])
    vs = np.array([x + dx, y + dy, 1.0])
    return np.linalg.norm(cross) / (np.linalg.norm(vp) * np.linalg.norm(vs))
