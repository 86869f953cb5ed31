"""app/measure/bench/lockstep.py (the lockstep suite): a warp's cost is 32 x its slowest lane, read
from the counting build's per-invocation slots."""
import numpy as np
import pytest

from app.measure.bench.lockstep import lockstep, lockstep_markdown, measure, measure_lockstep
from app.measure.bench.methods import configure, parse_methods
from app.measure.bench.suites import LOCKSTEP
from app.gpu.renderer import Renderer
from app.model.params import load_scene


def test_a_warp_costs_its_slowest_lane_times_its_lanes():
    counts = np.ones(16 * 8, np.uint32)
    assert lockstep(counts, 16, 8) == 16 * 8            # equal lanes: no waiting
    counts[0] = 10                                      # one slow lane in the warp of x 0..7, y 0..3
    assert lockstep(counts, 16, 8) == 32 * 10 + 3 * 32
    counts[4 * 16 + 0] = 10                             # (x 0, y 4): the warp below, another 32 x 10
    assert lockstep(counts, 16, 8) == 2 * 32 * 10 + 2 * 32


def test_lanes_outside_the_grid_occupy_their_warp():
    counts = np.full(10 * 5, 2, np.uint32)              # 10 x 5: warps of 8 x 4 overhang both ways
    assert lockstep(counts, 10, 5) == 2 * 32 * 4


def test_slots_add_up_to_the_counts_and_lockstep_bounds_them(gl_context):
    size = 48
    r = Renderer(gl_context, size, size, count_de_evaluations=True)
    try:
        r.counter.keep_slots = True
        classic, accel3 = parse_methods("classic,accel3")
        scene = configure(load_scene("cave"), accel3, True, size, size)
        row = measure(r, scene)
        counts = r.read().de_evaluations
        for name in ("pass1", "pass2", "pass3"):
            assert row[name]["de_per_pixel"] * size * size == pytest.approx(counts[name], rel=1e-12)
            assert "floor_ms" not in row[name]            # no latency probe given
            assert row[name]["lockstep_per_pixel"] >= row[name]["de_per_pixel"] > 0
        assert row["pass2"]["lockstep_per_pixel"] > row["pass2"]["de_per_pixel"]   # rays differ in length
        latency = {"per_evaluation_s": 1e-6, "per_iteration_s": 1e-7}
        row = measure(r, scene, latency)
        slots = r.counter.slots["pass2"]
        longest = max(1e-6 * e + 1e-7 * i for e, i in slots.tolist())
        assert row["pass2"]["floor_ms"] == pytest.approx(1e3 * longest)
        assert row["pass2"]["floor_ms"] >= 1e-3 * row["pass2"]["de_per_pixel"]   # the longest march, not the mean
    finally:
        r.release()


def test_the_lockstep_measurement_writes_a_row_per_configuration(gl_context):
    """The suite's measurement at a tiny size: one row per scene, shadows and method, each row's
    lockstep count at least its plain count, and a table row for each (no clock on llvmpipe)."""
    m = LOCKSTEP.with_overrides(size=(24, 16), frames=1)
    out = {}
    measure_lockstep(gl_context, m, out)
    rows = out["rows"]
    assert len(rows) == len(m.scenes) * 2 * len(m.methods)
    for row in rows.values():
        assert row["total"]["lockstep_per_pixel"] >= row["total"]["de_per_pixel"] > 0
    assert out["size"] == [24, 16]
    text = lockstep_markdown(out)
    assert all(f"| {r['scene']} | {'on' if r['shadows'] else 'off'} | {r['method']} |" in text for r in rows.values())
