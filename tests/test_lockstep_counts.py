"""bench/lockstep_counts.py: a warp's cost is 32 x its slowest lane, read from the counting build's
per-invocation slots."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))

from lockstep_counts import lockstep, measure  # noqa: E402

from app.measure.bench.methods import configure, parse_methods  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402
from app.model.params import load_scene  # noqa: E402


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
        row = measure(r, scene, size, scene.params.block)
        counts = r.read().de_evaluations
        for name in ("pass1", "pass2", "pass3"):
            assert row[name]["de_per_pixel"] * size * size == pytest.approx(counts[name], rel=1e-12)
            assert "floor_ms" not in row[name]            # no latency probe given
            assert row[name]["lockstep_per_pixel"] >= row[name]["de_per_pixel"] > 0
        assert row["pass2"]["lockstep_per_pixel"] > row["pass2"]["de_per_pixel"]   # rays differ in length
        latency = {"per_evaluation_s": 1e-6, "per_iteration_s": 1e-7}
        row = measure(r, scene, size, scene.params.block, latency)
        slots = r.counter.slots["pass2"]
        longest = max(1e-6 * e + 1e-7 * i for e, i in slots.tolist())
        assert row["pass2"]["floor_ms"] == pytest.approx(1e3 * longest)
        assert row["pass2"]["floor_ms"] >= 1e-3 * row["pass2"]["de_per_pixel"]   # the longest march, not the mean
    finally:
        r.release()


def test_refill_split():
    from lockstep_counts import refill_split
    assert refill_split(960, 960) == (960 * 960, 64 * 7)
    assert refill_split(37, 23) == (5 * 6 * 32, 64)      # 5 x 6 blocks of 8 x 4; a ray per lane


def test_refill_model_hands_a_free_lane_the_next_ray():
    """A 16 x 16 image as one group of 64 lanes with 4 rays each, ray 0 of cost 100, the rest 1. The
    grid's 8 warps: the slow one runs 100 steps, the others 1. With refill the first 64 rays go to
    lanes 0..63, and the 192 others to whichever lane is free first (ties by lane): lanes 1..63 take
    three rounds of 63 and lanes 1, 2, 3 the last three, so warp 0 runs 100 steps (lane 0) and warp 1
    4."""
    from lockstep_counts import refill_lockstep
    counts = np.ones(16 * 16, np.uint32)
    counts[0] = 100
    assert lockstep(counts, 16, 16) == 32 * 100 + 7 * 32
    assert refill_lockstep(counts, 16, 16, per_group=256) == 32 * 100 + 32 * 4
    uniform = np.full(16 * 16, 3, np.uint32)
    assert refill_lockstep(uniform, 16, 16, per_group=256) == lockstep(uniform, 16, 16)   # nothing to balance
