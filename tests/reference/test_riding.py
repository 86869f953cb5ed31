"""The riding test (chapter 4) is geometrically right and conservative; the thesis' Eq. 4.4 is not."""

import numpy as np
import pytest

from app.reference import riding
from app.gpu.shaders import load


def random_chain(rng, n=40, log_scale=(-4, 3)):
    """Balls along the primary ray as a march produces them: t_0 = 0, t_{j+1} = t_j + r_j, and
    r_{j+1} <= 2 r_j (the DE is 1-Lipschitz), at a random overall scale."""
    scale = 10.0 ** rng.uniform(*log_scale)
    rs = [scale * rng.uniform(0.05, 1.0)]
    for _ in range(n - 1):
        rs.append(rs[-1] * rng.choice([rng.uniform(0.02, 2.0), rng.uniform(0.7, 1.3), 2.0]))
    rs = np.array(rs)
    ts = np.concatenate([[0.0], np.cumsum(rs[:-1])])
    return ts, rs


def secondary_points(s_max, sin_t, cos_t, ts, rs, n=1500):
    """(x, h) of points of the secondary ray in [0, s_max]: evenly spaced plus where it crosses
    every radical plane (the places where leaving the union would start)."""
    s = np.linspace(0.0, s_max, n)
    d = np.diff(ts)
    a = (d * d + rs[:-1] ** 2 - rs[1:] ** 2) / (2 * d)
    crossings = (ts[:-1] + a) / cos_t
    s = np.concatenate([s, crossings[(crossings > 0) & (crossings < s_max)], [s_max]])
    return s * cos_t, s * sin_t


def test_riding_never_leaves_the_union_of_de_spheres(rng):
    """Over many random sphere chains and slopes, no point of a secondary ray before its riding
    distance lies outside the union of the DE spheres."""
    rode = 0
    for _ in range(3000):
        ts, rs = random_chain(rng)
        theta = 10.0 ** rng.uniform(-6, -0.3)
        sin_t, cos_t = np.sin(theta), np.cos(theta)
        s, steps = riding.riding_distance(ts, rs, sin_t, cos_t)
        assert 1 <= steps <= len(ts)
        x, h = secondary_points(s, sin_t, cos_t, ts, rs)
        inside = riding.inside_union(x, h, ts, rs)
        assert inside.all(), f"theta={theta}, s={s}, first outside at x={x[~inside][0]}"
        rode += steps > 1
    assert rode > 1000   # the test exercised real rides, not just ball 0


def test_riding_is_scale_invariant(rng):
    """Lengths in, length out: scaling the scene scales the riding distance (Eq. 4.4 fails this)."""
    for _ in range(200):
        ts, rs = random_chain(rng)
        theta = 10.0 ** rng.uniform(-4, -1)
        s1, n1 = riding.riding_distance(ts, rs, np.sin(theta), np.cos(theta))
        s2, n2 = riding.riding_distance(ts * 1024, rs * 1024, np.sin(theta), np.cos(theta))
        assert n1 == n2 and s2 == pytest.approx(s1 * 1024, rel=1e-9)   # 1024: exact in binary


def test_thesis_eq_4_4_lets_rays_leave_the_union(rng):
    """The rule as printed (Eq. 4.1-4.5) is not conservative: with spheres larger than one unit
    (its r^2 - 0.5 r^2 / r' then over-states the neck) it rides out of the spheres; and its
    verdict on one chain changes with the unit of length."""
    escaped = 0
    for _ in range(500):
        ts, rs = random_chain(rng, log_scale=(0.5, 3))
        theta = 10.0 ** rng.uniform(-4, -1)
        k = 2 * np.sin(theta / 2)          # Eq. 4.1: |d_s - d_p| for unit directions
        t_ride = riding.thesis_riding_distance(ts, rs, k)
        x, h = secondary_points(t_ride, np.sin(theta), np.cos(theta), ts, rs)
        escaped += not riding.inside_union(x, h, ts, rs).all()
    assert escaped >= 5

    ts, rs = random_chain(np.random.default_rng(3), log_scale=(0, 0))
    k = 2 * np.sin(1e-2 / 2)
    in_millimetres = riding.thesis_riding_distance(ts * 1000, rs * 1000, k) / 1000
    in_metres = riding.thesis_riding_distance(ts, rs, k)
    assert in_millimetres != pytest.approx(in_metres)


def test_worst_placed_ray_bounds_the_ring():
    """A ride computed for the ring's largest angle is safe for every smaller angle."""
    ts, rs = random_chain(np.random.default_rng(7))
    for theta in (1e-3, 1e-2, 5e-2):
        s_worst, _ = riding.riding_distance(ts, rs, np.sin(theta), np.cos(theta))
        for smaller in (theta * 0.5, theta * 0.9, 0.0):
            x, h = secondary_points(s_worst, np.sin(smaller), np.cos(smaller), ts, rs)
            assert riding.inside_union(x, h, ts, rs).all()
            s_own, _ = riding.riding_distance(ts, rs, np.sin(smaller), np.cos(smaller))
            assert s_own >= s_worst * (1 - 1e-12)


def test_neck_formula_is_the_sphere_intersection(rng):
    """For a full step (d = r'), the neck circle lies on both spheres; x_n matches Eq. 4.3."""
    for _ in range(100):
        r_prev = rng.uniform(0.1, 2.0)
        r_cur = r_prev * rng.uniform(0.05, 1.95)
        t_prev, t_cur = 1.0, 1.0 + r_prev
        m = (r_cur ** 2 - (t_cur - t_prev - r_prev) ** 2) / (2 * (t_cur - t_prev))
        x_n, h_n = t_prev + r_prev - m, np.sqrt(m * (2 * r_prev - m))
        assert (x_n - t_prev) ** 2 + h_n ** 2 == pytest.approx(r_prev ** 2)
        assert (x_n - t_cur) ** 2 + h_n ** 2 == pytest.approx(r_cur ** 2)
        assert x_n == pytest.approx(t_cur - 0.5 * r_cur ** 2 / r_prev)               # Eq. 4.3
        assert h_n == pytest.approx(r_cur * np.sqrt(1 - r_cur ** 2 / (4 * r_prev ** 2)))  # not Eq. 4.4


def test_ring_layout_is_figure_5_2():
    assert riding.ring_layout(3).tolist() == [[2, 1, 2], [1, 0, 1], [2, 1, 2]]
    assert riding.ring_layout(5).tolist() == [[5, 4, 3, 4, 5], [4, 2, 1, 2, 4], [3, 1, 0, 1, 3],
                                              [4, 2, 1, 2, 4], [5, 4, 3, 4, 5]]


def test_sin_theta_is_precise_for_tiny_angles():
    """The cross-product form keeps full relative precision where 1 - cos(theta) would not."""
    delta = (1e-5, 0.0)
    exact = np.sin(np.arctan(1e-5))
    assert riding.sin_theta_between((0.0, 0.0), delta) == pytest.approx(exact, rel=1e-9)


def test_gpu_riding_functions_match_numpy(ctx, rng, shader_copy):
    """shaders/riding.glsl computes what app/reference/riding.py computes (float32 vs float64)."""
    n = 4096
    r_prev = rng.uniform(0.01, 2.0, n)
    r_cur = r_prev * rng.uniform(0.01, 2.1, n)
    t_prev = rng.uniform(0.0, 5.0, n)
    t_cur = t_prev + r_prev
    theta = 10.0 ** rng.uniform(-5, -0.5, n)
    inputs = np.stack([t_prev, r_prev, t_cur, r_cur, np.sin(theta), np.cos(theta)], axis=1).astype("f4")
    (shader_copy / "probe_riding.comp").write_text(
        """#version 430
layout(local_size_x = 64) in;
#include "riding.glsl"
layout(std430, binding = 0) readonly buffer In { float inputs[]; };
layout(std430, binding = 1) writeonly buffer Out { vec2 outputs[]; };
void main() {
    uint i = gl_GlobalInvocationID.x;
    float v[6];
    for (int k = 0; k < 6; k++) v[k] = inputs[6u * i + uint(k)];
    bool pass = neckPasses(v[0], v[1], v[2], v[3], v[4], v[5]);
    outputs[i] = vec2(pass ? 1.0 : 0.0, farExit(v[2], v[3], v[4], v[5]));
}""")
    src = load("probe_riding.comp", shader_dir=shader_copy)
    prog = ctx.compute_shader(src.text)
    inp = ctx.buffer(inputs.tobytes())
    out = ctx.buffer(reserve=n * 8)
    inp.bind_to_storage_buffer(0)
    out.bind_to_storage_buffer(1)
    prog.run(n // 64)
    got = np.frombuffer(out.read(), "f4").reshape(n, 2)
    want_pass = np.array([riding.neck_passes(*row) for row in inputs.astype(np.float64)])
    want_exit = np.array([riding.far_exit(*row[2:]) for row in inputs.astype(np.float64)])
    agree = (got[:, 0] > 0.5) == want_pass
    assert agree.mean() > 0.995          # disagreements only where float32 rounding decides a tie
    hit = want_exit > -np.inf
    np.testing.assert_allclose(got[hit, 1], want_exit[hit], rtol=1e-4, atol=1e-5)
    for b in (prog, inp, out):
        b.release()
