"""Frames timed two ways: GL timer queries per pass (the renderer's PassTimer) and wall time around
render + glFinish, with the readings a driver gets wrong left out."""

from __future__ import annotations

import time

import numpy as np

from app.gpu.clocks import sm_clocks
from app.model.params import Scene


#: a GL_TIME_ELAPSED read of 2^32 ns is the llvmpipe first-query garbage; such frames are dropped
GARBAGE_TIMER_MS = 4294.0
#: a frame whose GPU time is below 1/50 of its wall time was not timed by the driver (llvmpipe reads
#: ~0 ns for compute dispatches); such frames are dropped too
UNTRUSTED_TIMER_RATIO = 50.0


def wall_ms(ctx, render, frames: int) -> list[float]:
    """Wall ms of `frames` calls of render(), each finished (ctx.finish) before the next starts."""
    wall = []
    for _ in range(frames):
        started = time.perf_counter()
        render()
        ctx.finish()
        wall.append((time.perf_counter() - started) * 1e3)
    return wall


#: the least time frames are rendered before timing starts: a GPU that idled (the bench's CPU work
#: between configurations, seconds of FLIP) has lowered its clocks, and a few 1 ms frames do not
#: bring them back, so the configuration timed next would read slow
WARMUP_S = 0.6


def keep_busy(ctx, work, times: int, seconds: float) -> None:
    """Run `work()` at least `times` times and for at least `seconds`, each finished before the next:
    an idle GPU has lowered its clocks and raises them only under load for a while."""
    started, n = time.perf_counter(), 0
    while n < times or time.perf_counter() - started < seconds:
        work()
        ctx.finish()
        n += 1


def warm_up(ctx, renderer, scene: Scene, frames: int, seconds: float = WARMUP_S) -> None:
    """Render at least `frames` frames and for at least `seconds`, each finished before the next."""
    keep_busy(ctx, lambda: renderer.render(scene), frames, seconds)


def spread(values) -> dict:
    v = np.asarray(values, np.float64)
    if v.size == 0:
        return {"median": None, "q1": None, "q3": None, "min": None, "max": None, "n": 0}
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "min": float(v.min()),
            "max": float(v.max()), "n": int(v.size)}


#: a configuration whose SM clock reads below this fraction of the card's maximum after its frames
#: is warmed up for longer and timed again, at most CLOCK_ATTEMPTS times in all
CLOCK_FRACTION = 0.9
CLOCK_ATTEMPTS = 3


def time_frames(ctx, renderer, scene: Scene, frames: int, warmup: int, warmup_s: float = WARMUP_S) -> dict:
    """_time_once, with the SM clock read after the frames (`sm_clock_mhz`, `sm_clock_max_mhz`, where
    nvidia-smi reports them): below CLOCK_FRACTION of the maximum, the configuration is warmed up for
    twice as long and timed again (`clock_attempts`). warmup_s = 0 times it once, whatever the clock
    (to time a cold clock on purpose)."""
    seconds = warmup_s
    for attempt in range(1, CLOCK_ATTEMPTS + 1):
        result = _time_once(ctx, renderer, scene, frames, warmup, seconds)
        clocks = sm_clocks()
        result.update(sm_clock_mhz=clocks and clocks[0], sm_clock_max_mhz=clocks and clocks[1],
                      clock_attempts=attempt)
        if clocks is None or clocks[0] >= CLOCK_FRACTION * clocks[1] or warmup_s == 0:
            break
        seconds = 2 * seconds
    return result


def trusted_reading(gpu_ms: float, wall_ms: float) -> bool:
    """Whether a GPU timer read is a timing: below GARBAGE_TIMER_MS, and at least
    1/UNTRUSTED_TIMER_RATIO of the wall time around it."""
    return wall_ms / UNTRUSTED_TIMER_RATIO <= gpu_ms < GARBAGE_TIMER_MS


def _time_once(ctx, renderer, scene: Scene, frames: int, warmup: int, warmup_s: float) -> dict:
    """GPU ms per pass and per frame (timer queries) and wall ms, over `frames` after `warmup`
    frames and at least `warmup_s` seconds of frames.

    Each frame is finished (ctx.finish) before the next starts, for its wall time; the timer
    queries are collected after all of them (renderer.timer), so reading them stalls nothing.
    A timer read of 2^32 ns or more (GARBAGE_TIMER_MS) is a driver's garbage (llvmpipe gives it for
    the first query of a process), and so is a frame timed at under 1/UNTRUSTED_TIMER_RATIO of its
    wall time; such frames are left out, and where no frame has a clean GPU
    total, `ms` (the number tables use) falls back to wall time.
    """
    warm_up(ctx, renderer, scene, warmup, warmup_s)
    renderer.timer.wait()
    wall = wall_ms(ctx, lambda: renderer.render(scene), frames)
    renderer.timer.wait()
    per_pass: dict[str, list[float]] = {}
    totals, garbage = [], 0
    floor = min(wall) / UNTRUSTED_TIMER_RATIO
    # the timed frames are the newest `frames` collected (the warm-up's were collected before
    # them); counted from the end, as `completed` keeps only its newest entries
    for timings in list(renderer.timer.completed)[-frames:]:
        if sum(timings.values()) < floor:     # llvmpipe: compute dispatches read ~0 ns
            garbage += 1
            continue
        clean = {k: v for k, v in timings.items() if v < GARBAGE_TIMER_MS}
        for k, v in clean.items():
            per_pass.setdefault(k, []).append(v)
        if len(clean) == len(timings):
            totals.append(sum(timings.values()))
        else:
            garbage += 1
    gpu, wall_s = spread(totals), spread(wall)
    source = "gpu" if gpu["n"] else "wall"
    return {"ms": gpu if source == "gpu" else wall_s, "ms_source": source, "total_ms": gpu,
            "passes_ms": {k: spread(v) for k, v in per_pass.items()}, "wall_ms": wall_s,
            "frames_ms": [round(x, 6) for x in totals], "frames_with_garbage_timer": garbage}
