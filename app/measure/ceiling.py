"""The ceiling of the renderer: DE evaluations per second when the GPU does nothing else.

shaders/de_throughput.comp evaluates the DE with the render's own specialisation (renderer.de_defines)
at many points, once with neighbouring invocations on neighbouring points (`coherent`: no
divergence between the lanes of a warp), once on independent random points (`divergent`), and once
on neighbouring points whose orbits never escape (`saturated`: every evaluation runs all its
iterations). The cost of a DE evaluation is its iterations of the fractal's map, and a frame's points
(most of them escaping after one or two iterations) iterate less per evaluation than these, so the
ceiling is given in iterations per second: `ceiling_iterations`, the most of the three kinds (the
saturated one for the Mandelbulb). No frame can iterate faster than that, since its evaluations
iterate at most as often and also march; a frame's iterations per second divided by it is how far the
renderer is from the card.
"""

from __future__ import annotations

import time

import numpy as np

from app.model import fractals
from app.model.parameters import uniform_values
from app.model.params import Scene
from app.gpu.precision_choice import precision_defines
from app.gpu.specialisation import de_defines
from app.gpu.shaders import SHADER_DIR, load
from app.gpu.clocks import sm_clocks
from app.gpu.frame_timing import WARMUP_S, keep_busy, trusted_reading
from app.gpu.timing import PassTimer

#: invocations x samples per dispatch: 67 M evaluations, over 15 times an H100 full (132 SMs x 2048 threads)
INVOCATIONS = 1 << 22
SAMPLES = 16

#: the probe's point sets (shaders/de_throughput.comp)
KINDS = ("coherent", "divergent", "saturated")


def de_throughput(ctx, scene: Scene, *, de_kind: str = "auto", precision: str = "float", repeats: int = 5,
                  invocations: int = INVOCATIONS, samples: int = SAMPLES, shader_dir=SHADER_DIR) -> dict:
    """{KIND: DE/s} per KINDS from GPU timer queries (None where the driver's timer reads nothing
    trustworthy, as llvmpipe's does for compute), and the same from wall time (`KIND_wall`: each
    dispatch finished before the clock stops), the best of `repeats` dispatches; `KIND_iterations`:
    iterations of the fractal's map per second (a separate counting dispatch counts them);
    `ceiling_iterations` and `ceiling_kind`: the most iterations per second of the kinds and which
    kind gave it, the ceiling a frame's own iteration rate compares with. `precision`: the DE build
    of a float or a double render (app/gpu/precision_choice.py)."""
    out = {}
    grid = _grid(invocations // 64)
    timer = PassTimer(ctx)
    buf = ctx.buffer(reserve=4 * invocations)
    buf.bind_to_storage_buffer(0)
    try:
        for kind in KINDS:
            prog = _program(ctx, scene, de_kind, precision, kind, samples, shader_dir, counting=False)
            readings = _timed_runs(ctx, timer, prog, grid, repeats)
            clocks = sm_clocks()
            out[kind + "_sm_clock_mhz"] = clocks and clocks[0]
            out["sm_clock_max_mhz"] = clocks and clocks[1]
            prog.release()
            trusted = [gpu for gpu, wall in readings if trusted_reading(gpu, wall)]
            out[kind] = 1e3 * invocations * samples / min(trusted) if trusted else None
            out[kind + "_wall"] = 1e3 * invocations * samples / min(wall for _, wall in readings)
            counting = _program(ctx, scene, de_kind, precision, kind, samples, shader_dir, counting=True)
            counting.run(*grid)
            iterations = float(np.frombuffer(buf.read(), "f4").sum(dtype=np.float64))
            counting.release()
            out[kind + "_iterations_per_evaluation"] = iterations / (invocations * samples)
            out[kind + "_iterations"] = (None if out[kind] is None else
                                         out[kind] * out[kind + "_iterations_per_evaluation"])
    finally:
        buf.release()
        timer.release()
    timed = [k for k in KINDS if out[k] is not None]
    out["ceiling_kind"] = max(timed, key=lambda k: out[k + "_iterations"]) if timed else None
    out["ceiling_iterations"] = out[out["ceiling_kind"] + "_iterations"] if timed else None
    return out


#: DE evaluations in a row per invocation of the latency probe
CHAIN = 2048


def de_latency(ctx, scene: Scene, *, de_kind: str = "auto", repeats: int = 5, chain: int = CHAIN,
               clock: str = "gpu", shader_dir=SHADER_DIR) -> dict | None:
    """The time of one DE evaluation when it cannot overlap with another (shaders/de_latency.comp:
    one warp, each evaluation's point waiting for the last result, as a march's do), on saturated
    points (every iteration run) and escaping ones: `KIND_s` per evaluation and `KIND_iterations`
    per evaluation; from the two, time = per_evaluation_s + per_iteration_s x iterations. A pass
    lasts at least its longest such chain (app/measure/bench/lockstep.py). clock "gpu": timer queries,
    None where they are not trusted (llvmpipe); "wall": perf_counter around each finished dispatch
    (driver overhead included: a check of the probe where no GPU clock is)."""
    timer = PassTimer(ctx)
    buf = ctx.buffer(reserve=4 * 32)
    buf.bind_to_storage_buffer(0)
    out = {}
    try:
        for kind in ("saturated", "escaping"):
            defines = {**de_defines(scene, de_kind), "CHAIN": chain, "SATURATED": kind == "saturated"}
            prog = _compiled(ctx, scene, "de_latency.comp", defines, shader_dir)
            readings = _timed_runs(ctx, timer, prog, (1, 1), repeats)
            prog.release()
            seconds = [(wall if clock == "wall" else gpu) / 1e3 / chain for gpu, wall in readings
                       if clock == "wall" or trusted_reading(gpu, wall)]
            counting = _compiled(ctx, scene, "de_latency.comp", {**defines, "COUNT_DE_EVALUATIONS": True}, shader_dir)
            counting.run(1)
            out[kind + "_iterations"] = float(np.frombuffer(buf.read(), "f4").max()) / chain
            counting.release()
            if not seconds:
                return None
            out[kind + "_s"] = min(seconds)
    finally:
        buf.release()
        timer.release()
    di = out["saturated_iterations"] - out["escaping_iterations"]
    out["per_iteration_s"] = (out["saturated_s"] - out["escaping_s"]) / di
    out["per_evaluation_s"] = out["escaping_s"] - out["per_iteration_s"] * out["escaping_iterations"]
    return out


def _timed_runs(ctx, timer: PassTimer, prog, grid: tuple[int, int], repeats: int,
                warmup_s: float = WARMUP_S) -> list[tuple[float, float]]:
    """(GPU ms, wall ms) of `repeats` dispatches of prog over `grid` work groups, each finished before
    the wall clock stops, after dispatches of it for at least `warmup_s` seconds: an idle GPU runs
    its SMs at a fraction of their clock (an H100 at about 400 MHz of 1980) and takes a while to
    raise it, and one dispatch of a few milliseconds does not."""
    keep_busy(ctx, lambda: prog.run(*grid), 1, warmup_s)
    readings = []
    for _ in range(repeats):
        started = time.perf_counter()
        timer.begin_frame()
        timer.begin("probe")
        prog.run(*grid)
        timer.end()
        timer.end_frame()
        ctx.finish()
        wall_ms = 1e3 * (time.perf_counter() - started)
        readings.append((timer.wait()["probe"], wall_ms))
    return readings


def _grid(groups: int) -> tuple[int, int]:
    """(x, y) work groups, x * y == groups, x at most 32768: GL guarantees only 65535 per dimension."""
    x = groups
    while x > 32768:
        if x % 2:
            raise ValueError(f"{groups} work groups do not split into rows of at most 32768")
        x //= 2
    return x, groups // x


def _program(ctx, scene: Scene, de_kind: str, precision: str, kind: str, samples: int, shader_dir, counting: bool):
    """shaders/de_throughput.comp with the render's DE build, its uniforms set."""
    de = de_defines(scene, de_kind)
    defines = {**de, "PRECISION_DOUBLE": precision_defines(precision, de)["PRECISION_DOUBLE"],
               "SAMPLES": samples, "COHERENT": kind == "coherent",
               "SATURATED": kind == "saturated",
               "COUNT_DE_EVALUATIONS": counting}
    return _compiled(ctx, scene, "de_throughput.comp", defines, shader_dir)


def _compiled(ctx, scene: Scene, name: str, defines: dict, shader_dir):
    """A probe's compute shader with the scene's uniforms set."""
    p = scene.params
    prog = ctx.compute_shader(load(name, defines, shader_dir=shader_dir).text)
    for name, value in {**uniform_values(p), **fractals.radii(scene.fractal, p)}.items():
        if name in prog:
            prog[name].value = value
    return prog
