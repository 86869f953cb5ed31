"""Relaxed sphere tracing (shaders/march_relaxed.glsl, app/gpu/march_relaxation.py).

On the CPU, with exact distance functions (unions of balls): the relaxed marches never step
across the set, so every hit lies before the ray's first crossing, and a ray that crosses the set
is never missed while steps last. On the GPU (llvmpipe): the relaxed loop with omega = 1 is the
plain march to the bit; every variant draws the plain march's hit mask within a stated tolerance
of the float64 reference march; pass 1's riding record does not depend on the variant.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from app.gpu import march_relaxation as mr
from app.analysis.reference_march import mask_disagreement, reference_frame
from app.gpu.renderer import Renderer, accel_dtype
from conftest import render, small_scene

VARIANTS = ("keinert", "ban")
#: % of the compared pixels whose hit differs from the float64 reference march: the plain march's
#: own disagreement (measured 0 .. 0.3 % at 64 x 64 on llvmpipe) plus this margin for a variant
MASK_MARGIN_PCT = 0.5
#: % of the pixels the plain march hits that a variant may miss (silhouettes grazed by the hit shell)
LOST_HITS_PCT = 1.0


def balls_de(centres: np.ndarray, radii: np.ndarray, origin: np.ndarray, direction: np.ndarray):
    """The exact distance along the ray to a union of balls, as a function of the ray parameter."""
    def de(t):
        p = origin + t * direction
        return float(np.min(np.linalg.norm(centres - p, axis=1) - radii))
    return de


def first_crossing(centres, radii, origin, direction) -> float:
    """Smallest t >= 0 at which the ray enters a ball (inf if none)."""
    best = math.inf
    for c, r in zip(centres, radii):
        oc = origin - c
        b = float(oc @ direction)
        disc = b * b - (float(oc @ oc) - r * r)
        if disc >= 0 and -b + math.sqrt(disc) >= 0:
            best = min(best, max(0.0, -b - math.sqrt(disc)))
    return best


def coordinate(low, high):
    """Multiples of 1/1000 (no subnormal squares under np.errstate(all="raise"))."""
    return st.integers(int(low * 1000), int(high * 1000)).map(lambda k: k / 1000.0)


scenes = st.tuples(
    st.lists(st.tuples(coordinate(-3, 3), coordinate(-3, 3), coordinate(2, 12), coordinate(0.05, 1.5)),
             min_size=1, max_size=6),
    coordinate(-0.6, 0.6), coordinate(-0.6, 0.6))


@settings(max_examples=300, deadline=None)
@given(scenes, st.sampled_from(("none", *VARIANTS)))
def test_relaxed_marches_never_step_across_the_set(scene, relaxation):
    """Balls on the far side of the origin, a ray towards them: the hit (if any) is no farther than
    the first crossing, every accepted step was covered by two balls, and a crossing is reached."""
    balls, dx, dy = scene
    centres = np.array([b[:3] for b in balls])
    radii = np.array([b[3] for b in balls])
    origin = np.zeros(3)
    direction = np.array([dx, dy, 1.0]) / math.sqrt(dx * dx + dy * dy + 1.0)
    de = balls_de(centres, radii, origin, direction)
    if de(0.0) <= 0.0:
        return
    t_cross = first_crossing(centres, radii, origin, direction)
    hit, t, steps, evaluated = mr.march(de, t_end=20.0, alpha=1e-4, max_steps=5000, relaxation=relaxation)
    assert steps == len(evaluated)
    if hit:
        assert t <= t_cross * (1 + 1e-9) + 1e-12
    if t_cross < 19.0:
        assert hit, f"missed a crossing at {t_cross} ({relaxation}, {steps} steps)"
        assert de(t) < 1e-4 * t + 1e-12


def test_omega_one_is_the_plain_march_on_the_cpu():
    de = balls_de(np.array([[0.3, 0.0, 5.0]]), np.array([1.0]), np.zeros(3), np.array([0.0, 0.0, 1.0]))
    plain = mr.march(de, 20.0, 1e-3, 50)
    saved = mr.OMEGA
    try:
        mr.OMEGA = 1.0
        assert mr.march(de, 20.0, 1e-3, 50, "keinert")[:3] == plain[:3]
    finally:
        mr.OMEGA = saved


def test_relaxation_defines_and_bad_names():
    assert mr.relaxation_defines("none") == {}
    assert mr.relaxation_defines("keinert") == {"MARCH_RELAXATION": 1}
    assert mr.relaxation_defines("ban") == {"MARCH_RELAXATION": 2}
    with pytest.raises(ValueError):
        mr.relaxation_defines("fast")


@pytest.mark.parametrize("method", ["classic", "accel"])
def test_relaxed_loop_with_omega_one_is_the_plain_march_on_the_gpu(ctx, method):
    """The relaxed loop, its steps forced to plain ones, takes the plain march's evaluations: the
    same image, depths and step counts, to the bit (shadows too)."""
    s = small_scene("front", (48, 48), method=method, shadows=True)
    plain = render(ctx, s)
    forced = render(ctx, s, extra_defines={"MARCH_RELAXATION": 1, "RELAXATION_OMEGA": "1.0"})
    assert np.array_equal(plain.color, forced.color)
    assert np.array_equal(plain.depth, forced.depth) and np.array_equal(plain.steps, forced.steps)


@pytest.mark.parametrize("scene_name", ["front", "cave"])
@pytest.mark.parametrize("method", ["classic", "accel"])
def test_variants_draw_the_plain_mask_against_the_float64_reference(ctx, scene_name, method):
    """Each variant's hit mask disagrees with the float64 CPU march on at most MASK_MARGIN_PCT more
    of the compared pixels than the plain march's, and loses at most LOST_HITS_PCT of its hits."""
    s = small_scene(scene_name, (64, 64), method=method, shadows=False)
    ref, decided = reference_frame(s)
    plain = render(ctx, s)
    plain_pct, n = mask_disagreement(plain.depth, plain.steps, s.params.steps, ref, decided)
    assert n >= 0.5 * 64 * 64    # the rest: rays out of steps (cave), or undecided by the reference
    for relaxation in VARIANTS:
        f = render(ctx, s, relaxation=relaxation)
        pct, _ = mask_disagreement(f.depth, f.steps, s.params.steps, ref, decided)
        assert pct <= plain_pct + MASK_MARGIN_PCT, (relaxation, pct, plain_pct)
        lost = plain.hit & ~f.hit
        assert 100.0 * lost.sum() / max(plain.hit.sum(), 1) <= LOST_HITS_PCT, relaxation
        both = plain.hit & f.hit & np.isfinite(ref)
        rel = np.abs(f.depth[both] - ref[both]) / ref[both]
        assert np.median(rel) < 0.01, (relaxation, float(np.median(rel)))


@pytest.mark.parametrize("relaxation", VARIANTS)
def test_pass_one_keeps_plain_steps(ctx, relaxation):
    """The riding record (every ring's riding distance and steps) is the same with the variant
    compiled in: pass 1 marches its primary rays with plain steps, so its chain of balls is the
    one tests/test_riding.py checks."""
    s = small_scene("front", (45, 45), method="accel", block=3, shadows=False)
    records = []
    for rel in ("none", relaxation):
        r = Renderer(ctx, s.width, s.height, relaxation=rel)
        try:
            r.render(s)
            ctx.finish()
            records.append(np.frombuffer(r._accel.read(), accel_dtype(3)).copy())
        finally:
            r.release()
    assert records[0].tobytes() == records[1].tobytes()
    assert (records[0]["riding_distance"][:, 1:] > 0).any()


def test_variants_spend_fewer_evaluations_somewhere(ctx):
    """Not a speed claim: the counting build shows the variants change the work (here: ban takes
    fewer pass-2 evaluations than the plain march on the accelerated front view)."""
    s = small_scene("front", (48, 48), method="accel", shadows=False)
    plain = render(ctx, s, count_de_evaluations=True)
    ban = render(ctx, s, count_de_evaluations=True, relaxation="ban")
    assert ban.de_evaluations["pass2"] < plain.de_evaluations["pass2"]
    assert ban.de_evaluations["pass1"] == plain.de_evaluations["pass1"]


@pytest.mark.parametrize("relaxation", VARIANTS)
def test_fragment_and_compute_passes_draw_the_same_relaxed_image(ctx, relaxation):
    """The step rule lives in march(), shared by both pass types: the same image to the bit."""
    s = small_scene("cave", (32, 32), method="accel", shadows=True)
    frames = [render(ctx, s, passes=p, relaxation=relaxation) for p in ("fragment", "compute")]
    assert np.array_equal(frames[0].color, frames[1].color)
    assert np.array_equal(frames[0].depth, frames[1].depth) and np.array_equal(frames[0].steps, frames[1].steps)
    plain = render(ctx, s)
    assert not np.array_equal(plain.steps, frames[1].steps)    # the variant was compiled in
