"""The DE on its own: its throughput when the GPU does nothing else (the ceiling, app/measure/ceiling.py),
the latency of one evaluation that waits for the last, and its error against the float64 DE.

The ceiling is what the frames are compared with (their iterations per second over the probe's); the
error says whether a faster DE is still right: relative error |DE_gpu - DE_64| / |DE_64| at points
outside the surface (DE > 0), half uniform in the ball of radius 1.3, half within 1e-2 of the
surface.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from app.measure.bench.markdown import ceiling_markdown, fnum
from app.measure.bench.table import measure_ceiling
from app.model.params import load_scene
from app.progress import Steps

#: the probe's samples per invocation (app/measure/ceiling.py SAMPLES); its invocations are a
#: measurement's width x height, 4096 x 1024 = its INVOCATIONS
PROBE_SAMPLES = 16

#: the DE builds whose error is measured: their specialisation (app/gpu/specialisation.de_defines)
DE_BUILDS = {"trig, uniform iterations": lambda p: {},
             "trig, iterations compiled in": lambda p: {"ITERATIONS": int(p.iterations)},
             "trig-free, iterations compiled in": lambda p: {"POWER_INTEGER": int(p.power),
                                                             "ITERATIONS": int(p.iterations)}}

#: the build that renders ship with for integer powers (the `auto` DE kind)
SHIPPED_DE_BUILD = "trig-free, iterations compiled in"


def probe_invocations(width: int, height: int) -> int:
    """width x height invocations, rounded up to whole work groups of 64 and, beyond 32768 groups, to
    a multiple of 32768 groups (app/measure/ceiling.py _grid splits them into rows of at most that)."""
    groups = math.ceil(width * height / 64)
    if groups > 32768:
        groups = math.ceil(groups / 32768) * 32768
    return 64 * groups


def sized_probe(width: int, height: int, repeats: int = 5):
    """app/measure/ceiling.py de_throughput over width x height invocations (probe_invocations) of
    PROBE_SAMPLES points, the best of `repeats` dispatches: table.measure_ceiling's `probe`."""
    from app.measure.ceiling import de_throughput

    def probe(ctx, scene, **kw):
        return de_throughput(ctx, scene, invocations=probe_invocations(width, height), samples=PROBE_SAMPLES,
                             repeats=repeats, **kw)
    return probe


def measure_probe(ctx, m, out: dict) -> None:
    """Measurement `m` (app/measure/bench/suites.py): the ceiling of its DE kinds in float and double
    (where there is a double build) at its first scene's parameters, over width x height invocations
    of PROBE_SAMPLES points, the best of m.frames dispatches; then the latency probe."""
    from app.measure.ceiling import de_latency
    from app.gpu.context import describe

    scene = load_scene(m.scenes[0])
    invocations = probe_invocations(*m.size)
    out.setdefault("device", describe(ctx))
    out.update(scene=scene.name, invocations=invocations, samples=PROBE_SAMPLES,
               repeats=m.frames, ceiling={}, latency=None)
    progress = Steps(2, m.name)
    try:
        out["ceiling"] = measure_ceiling(ctx, scene, {}, list(m.de), ("float", "double"),
                                         probe=sized_probe(*m.size, repeats=m.frames))
        progress.step("DE-throughput ceiling")
        out["latency"] = de_latency(ctx, scene, repeats=m.frames)
        progress.step("DE latency")
    finally:
        progress.close()


def probe_markdown(out: dict) -> str:
    lines = [f"{out.get('device')}: {out.get('invocations')} invocations x {out.get('samples')} points, best of "
             f"{out.get('repeats')} dispatches, {out.get('scene')}'s parameters", ""]
    if out.get("ceiling"):
        lines.append(ceiling_markdown(out["ceiling"]))
    lat = out.get("latency")
    lines += ["", f"Latency of one DE evaluation waiting for the last: {1e9 * lat['per_evaluation_s']:.1f} ns "
                  f"+ {1e9 * lat['per_iteration_s']:.1f} ns per iteration." if lat else
              "Latency: no trusted GPU clock."]
    return "\n".join(lines)


def accuracy_points(params, n: int = 10000, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """(points, float64 DE) outside the surface: up to n uniform in the ball of radius 1.3, plus those
    of them within 1e-2 of the surface again (the near field weighs double). The points are float32
    numbers, the points a float DE is given, so that the float64 DE at them measures the DE's own
    error and not the rounding of the positions (position_rounding says what that alone costs)."""
    from app.reference.de import de as de64

    rng = np.random.default_rng(seed)
    ball = rng.uniform(-1.3, 1.3, (4 * n, 3)).astype(np.float32).astype(np.float64)
    ball = ball[np.linalg.norm(ball, axis=1) < 1.3][:n]
    d = de64(ball, params.power, params.iterations, params.bailout)
    pts = np.concatenate([ball, ball[(d > 0) & (d < 1e-2)]])
    ref = de64(pts, params.power, params.iterations, params.bailout)
    keep = ref > 0
    return pts[keep], ref[keep]


def position_rounding(params, pts: np.ndarray, ref: np.ndarray) -> dict:
    """The float64 DE's relative change when its points move by the float32 rounding of positions
    (each coordinate by half an ulp, in a fixed random direction): the error every float DE inherits
    from its positions, whatever its arithmetic."""
    from app.reference.de import de as de64

    ulp = np.spacing(np.abs(pts).astype(np.float32)).astype(np.float64)
    sign = np.random.default_rng(11).choice([-1.0, 1.0], pts.shape)
    err = np.abs(de64(pts + 0.5 * ulp * sign, params.power, params.iterations, params.bailout) - ref) / ref
    return {"median": float(np.median(err)), "p99": float(np.percentile(err, 99))}


def measure_accuracy(ctx, m, out: dict) -> None:
    """Measurement `m`: the relative error of each DE_BUILDS build at accuracy_points, its first
    scene's parameters (its size does not matter)."""
    from app.gpu.context import describe
    from app.gpu.de_probe import gpu_de

    params = load_scene(m.scenes[0]).params
    pts, ref = accuracy_points(params)
    rows = []
    out.setdefault("device", describe(ctx))
    out.update(scene=m.scenes[0], points=len(pts), params=dataclasses.asdict(params), rows=rows,
               position_rounding=position_rounding(params, pts, ref))
    progress = Steps(len(DE_BUILDS), m.name)
    try:
        for name, defines in DE_BUILDS.items():
            g = gpu_de(ctx, pts.astype(np.float32), params, defines=defines(params)).astype(np.float64)
            err = np.abs(g - ref) / ref
            rows.append({"de": name, "shipped": name == SHIPPED_DE_BUILD, "median": float(np.median(err)),
                         "p99": float(np.percentile(err, 99)), "max": float(err.max())})
            progress.step(f"{name}: p99 {rows[-1]['p99']:.1e}")
    finally:
        progress.close()


def accuracy_markdown(out: dict) -> str:
    lines = [f"{out.get('device')}: DE relative error against the float64 DE at the same {out.get('points')} "
             f"float32 points outside the surface ({out.get('scene')}'s parameters)", "",
             "| DE build | median | p99 | max |", "|---|---|---|---|"]
    lines += [f"| {r['de']}{' (shipped)' if r['shipped'] else ''} | {fnum(r['median'], '.2e')} | "
              f"{fnum(r['p99'], '.2e')} | {fnum(r['max'], '.2e')} |" for r in out.get("rows", [])]
    rounding = out.get("position_rounding")
    if rounding:
        lines += ["", f"Rounding the points' coordinates by half a float32 ulp alone changes the float64 DE by "
                      f"{fnum(rounding['median'], '.2e')} (median), {fnum(rounding['p99'], '.2e')} (p99): "
                      "what any float DE inherits from its positions, on top of the error above."]
    return "\n".join(lines)
