"""app/reference/shadow_reuse.py: the walk that pays a shadow ray's uncertified steps, on hand-made and
random chains of balls against the smallest cover found by trying every choice; the floor's order in delta and its free
blocked rays; and the recorded march, step by step, against the renderer's shadow rule."""

import itertools

import numpy as np
import pytest

from app.model import camera as cam
from app.model.params import load_scene
from app.reference.march import reference_frame
from app.reference.shadow import shading_normals
from app.reference.shadow_reuse import (PENUMBRA_TOLERANCE, ShadowSteps, near_field_share, paid_evaluations,
                                        penumbra_bound, renderer_shadow_rays, reuse_floor, shadow_steps)


def chain(de):
    """A sphere-traced chain of balls: s_0 = 0, s_{i+1} = s_i + d_i (NaN-padded rows)."""
    de = np.atleast_2d(np.asarray(de, np.float64))
    s = np.concatenate([np.zeros((len(de), 1)), np.nancumsum(de, axis=1)[:, :-1]], axis=1)
    return np.where(np.isfinite(de), s, np.nan), de


def test_a_hand_made_chain_pays_exactly_its_uncovered_steps():
    """delta 0.01, steps at s = 0, 0.05, 0.065, 0.073, 0.085. Step 0's shrunk ball covers [0, 0.04);
    no other shrunk ball starts in it, so p evaluates step 1 itself (its own ball reaches 0.065);
    stuck again (step 2's shrunk ball is empty, step 3's starts at 0.071), p evaluates step 3, whose own
    ball, from 0.061, reaches the last step at 0.085: 2 own evaluations of 5."""
    s, de = chain([[0.05, 0.015, 0.008, 0.012, 0.018, np.nan]])
    assert paid_evaluations(s, de, 0.01).tolist() == [2]
    assert paid_evaluations(s, de, 0.0).tolist() == [0]
    # no cache: p's own balls alone, steps 0, 1 and 3 (step 3's ball reaches back over step 2's)
    assert paid_evaluations(s, de, 0.06).tolist() == [3]
    # the origin outside the first shrunk ball: p evaluates step 0, then step 1's shrunk ball joins
    s0, de0 = chain([[0.009, 0.015]])
    assert paid_evaluations(s0, de0, 0.01).tolist() == [1]
    # one delta per step: only step 1's shrunk ball empties
    per_step = np.array([[0.001, 0.02, 0.001, 0.001, 0.001, 0.001]])
    assert paid_evaluations(s, de, per_step).tolist() == [1]


def test_a_soft_shadow_pays_the_steps_whose_penumbra_term_the_cache_cannot_give():
    """k = 8, delta 1e-4: a step's term k d / s may be the smallest where k (d - delta) < s and is known
    to k delta / s; with s = 0.1 that is 8e-3, over the tolerance (2.6e-3), with s = 1 it is under it. So
    of the steps (s, d) = (0.1, 0.005) (term 0.4), (0.1, 0.02) (term 1.6: never the smallest) and
    (1, 0.05) (term 0.4, known to 8e-4) only the first is p's own; a hard shadow pays none of them."""
    s = np.array([[0.1, 0.1, 1.0]])
    de = np.array([[0.005, 0.02, 0.05]])
    assert penumbra_bound(s, de, 1e-4, 8.0).tolist() == [[True, False, False]]
    assert 8.0 * 1e-4 / 1.0 < PENUMBRA_TOLERANCE < 8.0 * 1e-4 / 0.1
    # on a chain (s = 0, 0.01, 0.015, 0.019) with k = 1.5 the three steps past the origin may set the
    # term and are known only to about 1e-2: p evaluates them (their full balls then cover the ray)
    sc, dc = chain([[0.01, 0.005, 0.004, 0.005, np.nan]])
    assert paid_evaluations(sc, dc, 1e-4).tolist() == [0]
    assert paid_evaluations(sc, dc, 1e-4, penumbra_k=1.5).tolist() == [3]
    assert paid_evaluations(sc, dc, 1e-4, penumbra_k=1e-3).tolist() == [0]   # terms known to 1e-5


def covers(s, de, delta, own, grid):
    """Whether the open intervals (s_i - r_i, s_i + r_i), r_i = d_i for the steps in `own` and d_i -
    delta for the rest, hold every grid point."""
    r = np.where(own, de, de - delta)
    return (np.abs(grid[:, None] - s[None, :]) < r[None, :]).any(axis=1).all()


@pytest.mark.parametrize("seed", range(5))
def test_the_walk_pays_the_fewest_own_steps_of_any_cover(seed):
    """Random chains of 8 steps whose DE changes by at most the step (a 1-Lipschitz DE): the walk's
    count is the smallest own set, over all 256, whose balls with the others' shrunk ones cover the
    ray from 0 up to its last step (on a grid of 1e-6)."""
    rng = np.random.default_rng(seed)
    de = [rng.uniform(0.01, 0.03)]
    for _ in range(7):
        de.append(de[-1] * rng.uniform(0.3, 1.9))
    s, d = chain([de])
    delta = rng.uniform(0.3, 0.9) * float(np.median(de))
    grid = np.linspace(0.0, s[0, -1], int(s[0, -1] / 1e-6), endpoint=False)
    fewest = min(len(own) for n in range(9) for own in itertools.combinations(range(8), n)
                 if covers(s[0], d[0], delta, np.isin(np.arange(8), own), grid))
    assert int(paid_evaluations(s, d, delta)[0]) == fewest


def synthetic_steps(rng, rays=50, steps=30):
    """Lit rays of random 1-Lipschitz chains (each DE 0.3-1.9x the last) of 3 to 29 steps."""
    de = 0.01 * np.cumprod(rng.uniform(0.3, 1.9, (rays, steps)), axis=1)
    lengths = rng.integers(3, steps, rays)
    de[np.arange(steps)[None, :] >= lengths[:, None]] = np.nan
    s, de = chain(de)
    return ShadowSteps(s, de, np.zeros(rays, bool), np.ones(rays, bool))


def test_the_floor_grows_with_delta_and_blocked_rays_are_free():
    rng = np.random.default_rng(1)
    steps = synthetic_steps(rng)
    floors = [reuse_floor(steps, delta) for delta in np.geomspace(1e-6, 1e3, 25)]
    assert all(a <= b for a, b in zip(floors, floors[1:]))
    no_cache = paid_evaluations(steps.s, steps.de, np.inf).sum() / steps.evaluations.sum()
    assert floors[0] == 0.0 and floors[-1] == no_cache and 0.5 < no_cache <= 1.0 and 0.0 < floors[12] < floors[-1]
    assert reuse_floor(steps, 0.0) == 0.0
    half = np.arange(len(steps.blocked)) % 2 == 0
    some_blocked = ShadowSteps(steps.s, steps.de, half, steps.decided)
    paid = paid_evaluations(steps.s, steps.de, 0.01)
    assert paid[half].sum() > 0
    assert reuse_floor(some_blocked, 0.01) == pytest.approx(paid[~half].sum() / steps.evaluations.sum())
    all_blocked = ShadowSteps(steps.s, steps.de, np.ones(len(half), bool), steps.decided)
    assert reuse_floor(all_blocked, 0.01) == 0.0
    per_ray = np.full(len(steps.blocked), 0.004)
    assert reuse_floor(steps, per_ray) == reuse_floor(steps, 0.004)
    assert near_field_share(steps, near=np.inf) == 1.0 and near_field_share(steps, near=0.0) == 0.0


def test_the_recorded_march_is_the_renderers_shadow_rule():
    """Shadow rays from float64 hit points at front (48 x 48, every third pixel): each recorded step
    follows from the last (s_{k+1} = s_k + d_k), a blocked ray's last step is its one with DE < shadow
    alpha s, a lit decided ray's last step passes its end."""
    scene = load_scene("front")
    p = scene.params
    size = 48
    j, i = np.mgrid[0:size:3, 0:size:3].reshape(2, -1).astype(float)
    scene = scene.__class__(**{**scene.__dict__, "width": size, "height": size})
    depth, decided = reference_frame(scene, i, j)
    hit = np.isfinite(depth) & decided
    c = scene.camera
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, size, size, i[hit], j[hit])
    points = np.asarray(c.eye) + depth[hit][:, None] * dirs
    angle = cam.pixel_angle(c.fov, size)
    normals = shading_normals(points, depth[hit], angle, p.power, p.iterations)
    origins, ray_dirs, ends = renderer_shadow_rays(points, normals, depth[hit], scene.lights[0].position, p.alpha,
                                                   p.power, p.shadow_alpha)
    steps = shadow_steps(origins, ray_dirs, ends, p.power, p.iterations, p.shadow_alpha, 100)
    n = steps.evaluations
    assert len(n) > 20 and steps.blocked.any() and (~steps.blocked).any() and steps.decided.all()
    for k in range(len(n)):
        s, d = steps.s[k, :n[k]], steps.de[k, :n[k]]
        assert np.isnan(steps.de[k, n[k]:]).all() and s[0] == 0.0
        np.testing.assert_allclose(s[1:], s[:-1] + d[:-1], rtol=1e-12)
        assert (d[:-1] >= p.shadow_alpha * s[:-1]).all()
        if steps.blocked[k]:
            assert d[-1] < p.shadow_alpha * s[-1]
        else:
            assert s[-1] + d[-1] > ends[k] and s[-1] <= ends[k]
