"""The SSBO's std430 layout of RayAccelerationData equals the numpy dtype on this GL driver."""

import numpy as np
import pytest

from app.gpu.renderer import Renderer, accel_dtype
from app.reference.riding import ring_count
from app.gpu.shaders import load
from helpers import small_scene

PROBE = """#version 430
layout(local_size_x = 1) in;
#include "accel_data.glsl"
void main() {
    uint i = gl_GlobalInvocationID.x;
    for (int q = 0; q < ACCELERATION_RAY_COUNT; q++) {
        rayAccelerators[i].ridingDistance[q] = float(i) * 100.0 + float(q);
        rayAccelerators[i].ridingSteps[q] = i * 1000u + uint(q) + 7u;
    }
}
"""


@pytest.mark.parametrize("block", [3, 5])
def test_std430_layout_matches_numpy_dtype(ctx, shader_copy, block):
    (shader_copy / "probe.comp").write_text(PROBE)
    prog = ctx.compute_shader(load("probe.comp", {"ACCELERATION_BLOCK_SIZE": block}, shader_dir=shader_copy).text)
    n, dtype = 5, accel_dtype(block)
    buf = ctx.buffer(reserve=n * dtype.itemsize + 64)       # slack: a wrong stride would write past n
    buf.write(np.full((n * dtype.itemsize + 64) // 4, 0xFFFFFFFF, "u4").tobytes())
    buf.bind_to_storage_buffer(0)
    prog.run(n)
    raw = buf.read()
    records = np.frombuffer(raw[:n * dtype.itemsize], dtype)
    q = np.arange(ring_count(block))
    for i in range(n):
        np.testing.assert_array_equal(records[i]["riding_distance"], i * 100.0 + q)
        np.testing.assert_array_equal(records[i]["riding_steps"], i * 1000 + q + 7)
    assert (np.frombuffer(raw[n * dtype.itemsize:], "u4") == 0xFFFFFFFF).all()
    buf.release()
    prog.release()


def test_pass1_records_are_sane(ctx):
    """After pass 1, riding distances are finite and non-negative, step counts within the limit (ring 0:
    one more, the mark of an exhausted ray's candidate), and
    outer rings (larger worst angle) almost never ride farther than inner ones: the riding distance
    is monotone in the angle for one chain of spheres (ties and float rounding aside)."""
    scene = small_scene("broccolis", (30, 30), method="accel", block=5, shadows=False)
    r = Renderer(ctx, 30, 30)
    r.render(scene)
    rec = np.frombuffer(r._accel.read(), accel_dtype(5))
    d = rec["riding_distance"]
    assert np.isfinite(d).all() and (d >= 0).all()
    assert (rec["riding_steps"][:, 1:] <= scene.params.steps).all()
    # ring 0 of an exhausted primary ray carries its best candidate, marked max steps + 1
    # (shaders/exhausted_best.glsl, the default --exhausted best)
    assert (rec["riding_steps"][:, 0] <= scene.params.steps + 1).all()
    # riding distance per ring is monotone non-increasing in the ring's worst angle (rings 1..5)
    assert (np.diff(d[:, 1:], axis=1) <= 1e-6).mean() > 0.95
    r.release()
