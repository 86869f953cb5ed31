"""Relaxed sphere tracing (issue 10, "then the march itself"): which variants exist, their
compile-time defines, and a float64 CPU mirror of shaders/march_relaxed.glsl for property tests.

    none     the plain march (Hart; thesis section 2.2): step = DE
    keinert  over-relaxation with fallback (Keinert et al. 2014): step = omega DE while consecutive
             balls overlap, plain steps after the first pair that does not
    ban      automatic step relaxation (Ban and Valasek 2023): step = 2 DE / (1 - m), m an
             exponential average of the DE's slope along the ray; a failed overlap takes one
             plain step and restarts the average

The variant applies to every march() call: pass 2's view rays (from the eye or a riding distance)
and pass 3's shadow rays. Pass 1's primary rays and the shadow riding pass keep plain steps (their
own loops), so the riding chain of consecutive balls t_{j+1} = t_j + r_j is unchanged.
docs/march-variants.md derives the overlap rule and lists the measurements.
"""

from __future__ import annotations


#: the variants, in the order bench reports them; "none" adds no define (the shipped programs)
RELAXATIONS = ("none", "keinert", "ban")
_DEFINE = {"keinert": 1, "ban": 2}
#: shaders/march_relaxed.glsl's defaults (RELAXATION_OMEGA, RELAXATION_SLOPE_WEIGHT, RELAXATION_OMEGA_MAX)
OMEGA = 1.2
SLOPE_WEIGHT = 0.3
OMEGA_MAX = 4.0


def check(relaxation: str) -> str:
    if relaxation not in RELAXATIONS:
        raise ValueError(f"relaxation must be one of {RELAXATIONS}, got {relaxation!r}")
    return relaxation


def relaxation_defines(relaxation: str) -> dict:
    """The defines that compile the variant into march(); none for the plain march."""
    check(relaxation)
    return {"MARCH_RELAXATION": _DEFINE[relaxation]} if relaxation in _DEFINE else {}


def _step(r: float, relax: float, relaxation: str) -> float:
    if relaxation == "keinert":
        return relax * r
    omega = 2.0 / (1.0 - relax) if relax < 1.0 else OMEGA_MAX
    return r * min(max(omega, 1.0), OMEGA_MAX)


def march(de, t_end: float, alpha: float, max_steps: int, relaxation: str = "none", t: float = 0.0):
    """The march of one ray on a distance function de(t) along it, in float64, as march() runs it
    on the GPU (march.glsl, march_relaxed.glsl). Returns (hit, t, steps, evaluated) where
    evaluated lists every parameter at which de was evaluated, accepted or not."""
    check(relaxation)
    steps, evaluated = 0, []
    if relaxation == "none":
        while steps < max_steps:
            d = de(t)
            evaluated.append(t)
            steps += 1
            if d < alpha * t:
                return True, t, steps, evaluated
            t += d
            if t > t_end:
                return False, t, steps, evaluated
        return False, t, steps, evaluated
    if steps >= max_steps:
        return False, t, steps, evaluated
    r = de(t)
    evaluated.append(t)
    steps += 1
    if r < alpha * t:
        return True, t, steps, evaluated
    relax = OMEGA if relaxation == "keinert" else -1.0
    z = _step(r, relax, relaxation)
    while steps < max_steps:
        if t + r > t_end:
            return False, t + r, steps, evaluated    # past t_end, as the plain march leaves
        big_t = t + z
        big_r = de(big_t)
        evaluated.append(big_t)
        steps += 1
        if z <= r + max(big_r, 0.0):
            if relaxation == "ban" and z > 0.0:
                relax += SLOPE_WEIGHT * ((big_r - r) / z - relax)
            t, r = big_t, big_r
            if r < alpha * t:
                return True, t, steps, evaluated
        else:
            relax = 1.0 if relaxation == "keinert" else -1.0
            z = r
            continue
        z = _step(r, relax, relaxation)
    return False, t, steps, evaluated
