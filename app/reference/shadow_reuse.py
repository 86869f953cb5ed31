"""A floor under the cost of any certified reuse of light 1's shadow visibility (issue 26: across the
frames of a flight with the light fixed, or from neighbouring points), in float64 on the CPU.

The shadow rays are the renderer's (shaders/shade.glsl, shadow_march.glsl), not the independent
expectation of app/reference/shadow.py: from the hit point p with shading normal n the ray starts at
o = p + 2 alpha t n, goes toward the light along the direction from p, and ends where it leaves the
ball of march.glsl's hit region about the world origin or reaches the light, or after its step
budget (then it counts lit, as the renderer counts it). `shadow_steps` records every DE evaluation
of such a march (app/reference/march.py's `reference_march`, with its `visit` hook).

The floor (docs/rendering/shadows.md, "What reuse can save"): a cached ray whose points lie within
delta of p's ray at the same parameter gives, at each of its steps (s_i, d_i), a ball of radius
d_i - delta about p's point at s_i that the fractal stays out of (the DE is 1-Lipschitz). A point of
p's ray in no such ball, nor in a ball of p's own evaluations (of full radius), is not proven
clear, so p must evaluate the DE there. With the cached steps standing for p's own (a neighbour's
march is p's march moved by delta), `paid_evaluations` counts the fewest own evaluations that leave
no such point. Blocked rays cost nothing (a scheme may call a pixel blocked without proof), so
`reuse_floor` is the lit rays' paid evaluations over all rays' evaluations.

With soft shadows (shaders/soft_shadow.glsl) a lit ray's value is the smallest penumbra term
k d / s over its steps, and a cached step gives p's term there only to within k delta / s (the DE
at p's point is d_i +- delta). A step whose term may be the smallest (k (d_i - delta) / s_i < 1) and
is known no better than PENUMBRA_TOLERANCE needs p's own evaluation there, whatever the balls cover.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.reference.de import hit_region_radius
from app.reference.march import reference_march

#: the near field of a shadow ray: its evaluations at s below this (issue 26's measure)
NEAR_FIELD = 0.03
#: how well a soft shadow's penumbra term must be known: 1/255 of the light after the smoothstep
#: (slope at most 1.5) that shaders/soft_shadow.glsl applies to it
PENUMBRA_TOLERANCE = 1.0 / (255.0 * 1.5)


@dataclass(frozen=True)
class ShadowSteps:
    """The DE evaluations of N shadow rays: step k of ray j at s[j, k] with DE de[j, k] (NaN past
    the ray's last evaluation)."""
    s: np.ndarray
    de: np.ndarray
    blocked: np.ndarray       # (N,) the ray passed the hit test DE < shadow_alpha s
    decided: np.ndarray       # (N,) False: it ran out of steps (the renderer counts it lit)

    @property
    def evaluations(self) -> np.ndarray:
        """(N,) DE evaluations of each ray."""
        return np.isfinite(self.de).sum(axis=1)


def renderer_shadow_rays(points, normals, depth, light, alpha: float, power: float,
                         shadow_alpha: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(origins, unit directions, ends) of the renderer's shadow rays from hit points (N, 3) at
    distance `depth` from the eye: o = p + 2 alpha t n, toward the light from p, ending at the light
    or where the ray leaves the hit region's ball (app/reference/de.py `hit_region_radius`)."""
    p = np.asarray(points, np.float64)
    origins = p + np.asarray(normals, np.float64) * (2.0 * alpha * np.asarray(depth, np.float64))[:, None]
    to_light = np.asarray(light, np.float64) - p
    light_distance = np.linalg.norm(to_light, axis=-1)
    dirs = to_light / light_distance[:, None]
    radius = np.array([hit_region_radius(power, shadow_alpha, o) for o in origins])
    b = (origins * dirs).sum(-1)
    leaves = -b + np.sqrt(np.maximum(b * b - ((origins * origins).sum(-1) - radius ** 2), 0.0))
    return origins, dirs, np.minimum(leaves, light_distance)


def shadow_steps(origins, dirs, ends, power: float, iterations: int, shadow_alpha: float,
                 max_steps: int) -> ShadowSteps:
    """March each ray from its origin along its direction until DE < shadow_alpha s (blocked), s past
    its end (lit) or max_steps evaluations (lit, undecided), recording every evaluation."""
    n = len(origins)
    s = np.full((n, max_steps), np.nan)
    de = np.full((n, max_steps), np.nan)
    column = [0]

    def record(rays, t, d):
        s[rays, column[0]] = t
        de[rays, column[0]] = d
        column[0] += 1

    depth, decided = reference_march(origins, dirs, power, iterations, shadow_alpha, max_steps,
                                     t_end=ends, visit=record)
    return ShadowSteps(s, de, np.isfinite(depth), decided)


def penumbra_bound(s, de, delta, k: float, tolerance: float = PENUMBRA_TOLERANCE) -> np.ndarray:
    """Steps (as s and de, with delta broadcast to them) where p needs its own evaluation for a soft
    shadow's penumbra: its term k d / s may be the ray's smallest (k (d - delta) / s < 1) and a
    cached step knows it only to within k delta / s, more than `tolerance`."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return (np.isfinite(de) & (s > 0.0) & (k * (de - delta) < s) & (k * delta > tolerance * s))


def paid_evaluations(s, de, delta, penumbra_k: float | None = None) -> np.ndarray:
    """Per ray (rows of s and de, NaN past the last step), the fewest evaluations p must make itself so
    that open balls cover its ray from the origin up to its last step, [0, s_last), where each step i of the march
    either is taken over from a cached ray within `delta` (a scalar, one per ray (N,) or one per step
    (N, S)): the interval (s_i - r_i, s_i + r_i) of p's ray with r_i = d_i - delta_i, free; or is p's
    own: r_i = d_i, for one evaluation. Greedy, which is optimal: from the covered stretch [0, f) the
    free intervals that start in it extend it as far as they reach; where none does, p pays for the
    step whose own interval starts in it and reaches furthest, and the free ones go on from there.
    With `penumbra_k` (soft shadows of that k) the steps `penumbra_bound` names are p's own, paid
    for and covering their full balls, before the cover."""
    s = np.asarray(s, np.float64)
    de = np.asarray(de, np.float64)
    delta = np.asarray(delta, np.float64)
    delta = np.broadcast_to(delta[:, None] if delta.ndim == 1 else delta, de.shape)
    here = np.isfinite(de)
    forced = penumbra_bound(s, de, delta, penumbra_k) if penumbra_k is not None else np.zeros(de.shape, bool)
    with np.errstate(invalid="ignore"):
        shrunk = np.where(forced, de, np.where(here & (de > delta), de - delta, np.nan))
    free_start, free_end = s - shrunk, s + shrunk             # NaN where empty or past the last step
    own_start, own_end = s - de, s + de
    last = np.where(here, s, -np.inf).max(axis=1, initial=-np.inf)
    f = np.zeros(len(de))
    paid = forced.sum(axis=1)
    open_ = last >= 0.0                                         # rays with steps still to cover
    while open_.any():
        while True:                                             # free intervals as far as they reach
            reach = np.where(free_start < f[:, None], free_end, -np.inf).max(axis=1)
            grown = open_ & (reach > f)
            if not grown.any():
                break
            f = np.where(grown, reach, f)
        open_ &= f < last
        reach = np.where(own_start < f[:, None], own_end, -np.inf).max(axis=1)
        open_ &= reach > f                                      # an own ball of DE <= 0 covers nothing
        f = np.where(open_, reach, f)
        paid += open_
    return paid


def reuse_floor(steps: ShadowSteps, delta, penumbra_k: float | None = None) -> float:
    """The lit rays' paid evaluations (`paid_evaluations`, soft shadows of k = penumbra_k if given) over
    all rays' evaluations: the least share of the plain shadow rays' DE work that a certified reuse
    scheme with cached rays within `delta` still pays (a blocked ray free)."""
    total = int(steps.evaluations.sum())
    if total == 0:
        return 0.0
    paid = paid_evaluations(steps.s, steps.de, delta, penumbra_k)
    return float(paid[~steps.blocked].sum()) / total


def near_field_share(steps: ShadowSteps, near: float = NEAR_FIELD) -> float:
    """The share of the evaluations made at s < near."""
    total = int(steps.evaluations.sum())
    with np.errstate(invalid="ignore"):
        return float((steps.s < near).sum()) / total if total else 0.0
