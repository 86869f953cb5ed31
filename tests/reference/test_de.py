"""The distance estimator: Listing 2.1's failure modes and their fixes; CPU and GPU agree."""

import numpy as np
import pytest

from app.reference.de import BOUND_MARGIN, HIT_BOUND_RATIO, de, de_listing_2_1, escape_radius
from app.gpu.de_probe import gpu_de
from app.model.params import RenderParams, bound_radius


def interior_points(rng, power=8.0, n=400):
    """Points of the set: orbits that stay within the bailout for 30 iterations."""
    c = rng.uniform(-1.2, 1.2, (20000, 3))
    inside = de(c, power, iterations=30) <= 0
    assert inside.sum() > n
    return c[inside][:n]


def test_listing_2_1_overestimates_far_away_and_the_fix_does_not(rng):
    """Far from the bulb Listing 2.1 returns more than the distance to the origin (a point of the
    set); the fixed DE stays below the distance to every sampled point of the set."""
    far = rng.normal(size=(300, 3))
    far *= (10.0 ** rng.uniform(0.5, 3, 300) / np.linalg.norm(far, axis=1))[:, None]
    assert (de_listing_2_1(far) > np.linalg.norm(far, axis=1)).any()
    pts = interior_points(rng)
    nearest = np.min(np.linalg.norm(far[:, None, :] - pts[None, :, :], axis=2), axis=1)
    assert (de(far) <= nearest).all()


def test_de_is_a_lower_bound_near_the_bulb(rng):
    """Between the bound radius and 2R (where Listing 2.1's formula applies) the DE does not
    exceed the distance to sampled points of the set."""
    pts = interior_points(rng)
    probe = rng.normal(size=(400, 3))
    probe *= (rng.uniform(1.15, 2.2, 400) / np.linalg.norm(probe, axis=1))[:, None]
    nearest = np.min(np.linalg.norm(probe[:, None, :] - pts[None, :, :], axis=2), axis=1)
    assert (de(probe) <= nearest).all()


def test_singular_points_give_finite_values():
    """Origin (r = 0), polar axis (atan(0, 0)), points inside with 64 iterations (dr overflow)."""
    pts = np.array([[0, 0, 0], [0, 0, 0.5], [0, 0, -0.9], [0, 0, 1e-30], [1e-20, 0, 0], [0.3, 0.2, 0.1]])
    with np.errstate(all="ignore"):
        assert np.isnan(de_listing_2_1(pts[:1])).all()
    for power in (2.0, 8.0, 16.0, 3.5):
        for iterations in (1, 10, 64):
            v = de(pts, power, iterations)
            assert np.isfinite(v).all()
            assert v[0] <= 0.0       # the origin is inside the set


def test_bound_radius_contains_the_set(rng):
    for power in (2.0, 3.0, 8.0, 16.0, 5.5):
        R = bound_radius(power)
        c = rng.normal(size=(2000, 3))
        c *= (R * rng.uniform(1.0001, 1.5, 2000) / np.linalg.norm(c, axis=1))[:, None]
        assert (de(c, power, iterations=40, bailout=64) > 0).all()


def test_an_orbit_that_never_escapes_pairs_z_and_dr_of_the_same_iterate(rng):
    """Listing 2.1 measures r at the top of a pass and updates dr at its end; an orbit that runs out
    of iterations leaves r one iterate behind dr, an estimate p r^(p-1) times too small. With one
    iteration that is (r - 1) / 18 or so everywhere inside the bailout ball, and the hit test
    DE < alpha t fires up to 0.9 units from the bulb. Fixed: |z| and dr of the same iterate."""
    c = rng.normal(size=(2000, 3))
    c *= (rng.uniform(1.2, 1.99, 2000) / np.linalg.norm(c, axis=1))[:, None]
    one, two = de(c, 8.0, iterations=1), de(c, 8.0, iterations=2)
    # every such point escapes in the second pass, so one iteration and two give the same estimate
    assert np.allclose(one, two, rtol=1e-12)
    assert (one > 0.8 * (np.linalg.norm(c, axis=1) - bound_radius(8.0)) - 0.05).all()   # of the order of the distance
    listing = de_listing_2_1(c, 8.0, iterations=1)
    assert (listing < 0.1 * one).all() and listing.max() < 0.004         # the stale pairing


@pytest.mark.parametrize("params", [RenderParams(), RenderParams(power=3.0, iterations=20, bailout=16.0),
                                    RenderParams(power=12.5, iterations=4), RenderParams(iterations=1)])
def test_gpu_de_matches_cpu_de(ctx, rng, params):
    """shaders/fractals/mandelbulb.glsl and app/reference/de.py agree (float32 GPU vs float64 CPU). Near and inside the set
    the iteration is chaotic and float32 orbits drift from float64 ones, so values are compared
    where the point is clearly outside (DE > 0.05) and signs (inside/outside) everywhere."""
    pts = rng.uniform(-1.6, 1.6, (2000, 3))
    pts = np.concatenate([pts, [[0, 0, 0], [0, 0, 0.7], [5, 0, 0], [0, 0, 300], [1000, 1, 2]]])
    want = de(pts, params.power, params.iterations, params.bailout)
    got = gpu_de(ctx, pts, params)
    assert np.isfinite(got).all()
    outside = want > 0.05
    assert outside.sum() > 500
    close = np.isclose(got, want, rtol=1e-3, atol=1e-5)
    assert close[outside].mean() > 0.99
    assert close[-3:].all()                               # far points: exact bound |p| - R
    assert np.mean(np.sign(got) == np.sign(want)) > 0.99


@pytest.mark.parametrize("power,bailout,iterations", [(2.0, 2.0, 10), (2.0, 64.0, 20), (2.0, 4.0, 1), (3.0, 2.0, 10),
                                                      (8.0, 2.0, 10), (8.0, 64.0, 64), (16.0, 64.0, 10)])
def test_outside_the_bounding_ball_the_de_is_at_least_a_fixed_share_of_the_bound(ctx, rng, power, bailout,
                                                                                   iterations):
    """The bounding ball of the hit region (shaders/march.glsl) rests on DE >= HIT_BOUND_RATIO x (|p| - R)
    outside BOUND_MARGIN x R: exactly 1 x in the far field, and the near-field formula's least share,
    sought over the parameter box, is 0.53 (power 2, at 1.05 R). Checked on the CPU mirror and on
    the GPU (float32), at random points between 1.05 R and 2.5 R."""
    R = bound_radius(power)
    p = rng.normal(size=(4000, 3))
    p *= (R * rng.uniform(BOUND_MARGIN, 2.5, 4000) / np.linalg.norm(p, axis=1))[:, None]
    bound = np.linalg.norm(p, axis=1) - R
    params = RenderParams(power=power, bailout=bailout, iterations=iterations)
    assert (de(p, power, iterations, bailout) >= 0.5 * bound).all()
    assert (gpu_de(ctx, p, params) >= HIT_BOUND_RATIO * bound).all()


@pytest.mark.parametrize("power", [11.0, 12.0, 16.0])
def test_a_large_bailout_at_a_high_power_does_not_overflow_float32(ctx, rng, power):
    """With bailout 64, |z|^p of an escaping orbit reached 64^16 ~ 1e29 and float32's length() of the
    next iterate overflowed to inf: an infinite DE, and the ray jumped past the bulb (at power 16 a
    view hit 2 % of its pixels instead of 81 %). The escape radius is capped at 10^(18/p)."""
    assert escape_radius(power, 64.0) == pytest.approx(10.0 ** (18.0 / power))
    pts = rng.uniform(-1.3, 1.3, (3000, 3))
    params = RenderParams(power=power, bailout=64.0, iterations=10)
    got = gpu_de(ctx, pts, params)
    assert np.isfinite(got).all()
    want = de(pts, power, 10, 64.0)
    outside = want > 0.05
    assert np.isclose(got, want, rtol=1e-3, atol=1e-5)[outside].mean() > 0.99
