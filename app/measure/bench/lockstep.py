"""Why fewer DE evaluations need not mean less GPU time: the work a GPU does in lockstep, and the
longest chain of evaluations a pass must wait for.

A GPU runs a compute shader's invocations in warps of 32 that step together: a warp's march takes as
many DE evaluations as its slowest lane, and its other lanes wait. So a pass costs the sum over warps
of 32 x (the warp's most evaluations), not the sum over lanes. This counts both, per pass, from each
invocation's own count (the counting build's slots). The pixel passes run in 8 x 8 work groups, pass
1 in 8 x 16 groups of blocks; with invocations numbered row by row (x fastest), a warp of 32 is 8
wide and 4 high in either. Warps of 32 are NVIDIA's (AMD's are 32 or 64): the layout is the
renderer's, the warp width an assumption, stated in the output.

"lockstep DE/px" is that sum divided by the pixels; "lane use" is DE/px over lockstep DE/px (1: no
lane ever waits). The passes whose grids are not modelled (the shadow bundles') count as plain sums.

Where the GPU clock is trusted each configuration is also timed (GPU ms per pass) and each pass gets
its floor: its longest invocation's evaluations and iterations at the latency of one DE evaluation
that waits for the last (app/measure/ceiling.py de_latency). No pass can finish before its longest march
does, however many SMs are idle.
"""

from __future__ import annotations

import math

import numpy as np

from app.measure.bench.methods import configure, look_label, parse_methods, with_looks
from app.gpu.renderer import Renderer
from app.model.params import load_scene
from app.progress import Steps

WARP = (8, 4)   # 32 invocations of an 8-wide work group, numbered x fastest
PASSES = ("pass1", "pass2", "pass3")


def warp_blocks(counts: np.ndarray, width: int, height: int) -> np.ndarray:
    """One count per invocation of a width x height grid as (block row, block column, warp lanes):
    the grid padded with zeros to whole 8 x 4 warps, each warp's 32 counts in lane order."""
    wx, wy = WARP
    grid = np.zeros((math.ceil(height / wy) * wy, math.ceil(width / wx) * wx), np.int64)
    grid[:height, :width] = counts[:width * height].reshape(height, width)
    return grid.reshape(grid.shape[0] // wy, wy, grid.shape[1] // wx, wx).transpose(0, 2, 1, 3).reshape(
        grid.shape[0] // wy, grid.shape[1] // wx, wx * wy)


def lockstep(counts: np.ndarray, width: int, height: int) -> int:
    """Sum over warps of (lanes per warp) x (the warp's most evaluations), for one count per
    invocation of a width x height grid (lanes outside the grid count 0 but occupy their warp)."""
    warps = warp_blocks(counts, width, height)
    return int(warps.max(axis=2).sum()) * warps.shape[2]


def pass_grid(name: str, width: int, height: int, block: int) -> tuple[int, int] | None:
    """The invocation grid of a pass whose slots are numbered row by row; None for one not modelled."""
    if name in ("pass2", "pass3"):
        return width, height
    if name == "pass1":
        return math.ceil(width / block), math.ceil(height / block)
    return None


def measure(renderer: Renderer, scene, latency: dict | None = None) -> dict:
    """Per pass of one counted render of `scene` (at its own size): DE/px, lockstep DE/px and, with
    a latency probe, the floor (ms) of its longest march; "total" sums DE/px and lockstep DE/px."""
    renderer.render(scene)
    width, height = scene.width, scene.height
    pixels = width * height
    out = {}
    for name, slots in renderer.counter.slots.items():
        evaluations, iterations = slots[:, 0], slots[:, 1]
        grid = pass_grid(name, width, height, scene.params.block)
        total = int(evaluations.sum(dtype=np.uint64))
        out[name] = {"de_per_pixel": total / pixels,
                     "lockstep_per_pixel": (lockstep(evaluations, *grid) if grid else total) / pixels}
        if latency is not None:
            chain = (latency["per_evaluation_s"] * evaluations
                     + latency["per_iteration_s"] * iterations.astype(np.float64))
            out[name]["floor_ms"] = 1e3 * float(chain.max())
    out["total"] = {k: sum(v[k] for v in out.values()) for k in ("de_per_pixel", "lockstep_per_pixel")}
    return out


def measure_lockstep(ctx, m, out: dict) -> None:
    """Measurement `m` (app/measure/bench/suites.py): its scenes x looks x shadows (on and off
    unless it says) x methods, compute passes, at its size; the GPU times (m.frames frames) and
    floors where the clock is trusted. Fills `out` as it goes."""
    from app.measure.ceiling import de_latency
    from app.gpu.context import describe
    from app.gpu.frame_timing import time_frames

    width, height = m.size
    methods = parse_methods(",".join(m.methods))
    shadow_modes = {"both": (False, True), "on": (True,), "off": (False,)}[m.shadows]
    scenes = with_looks([load_scene(n) for n in m.scenes], list(m.looks) if m.looks else None)
    counting = Renderer(ctx, width, height, count_de_evaluations=True)
    counting.counter.keep_slots = True
    timed = Renderer(ctx, width, height)
    progress = Steps(1 + len(scenes) * len(shadow_modes) * len(methods), m.name)
    rows = {}
    out.update(size=[width, height], warp=WARP[0] * WARP[1], latency=None, rows=rows)
    out.setdefault("device", describe(ctx))
    try:
        out["latency"] = latency = de_latency(ctx, scenes[0])
        progress.step("DE latency")
        for base_scene in scenes:
            for shadows in shadow_modes:
                for method in methods:
                    scene = configure(base_scene, method, shadows, width, height)
                    row = {"scene": scene.name, "look": look_label(scene), "shadows": shadows,
                           "method": method.label, **measure(counting, scene, latency)}
                    timing = time_frames(ctx, timed, scene, frames=m.frames, warmup=3) if latency else None
                    if timing and timing["ms_source"] == "gpu":
                        row["gpu_ms"] = timing["ms"]["median"]
                        for p, s in timing["passes_ms"].items():
                            row.setdefault(p, {})["gpu_ms"] = s["median"]
                    rows[f"{scene.name} {'on' if shadows else 'off'} {method.label}"
                         + ("" if row["look"] == "thesis" else f" {row['look']}")] = row
                    progress.step(f"{scene.name} shadows {'on' if shadows else 'off'} {method.label}")
    finally:
        counting.release()
        timed.release()
        progress.close()


def _cell(row: dict, p: str, key: str, fmt: str = ".2f") -> str:
    return format(row[p][key], fmt) if p in row and row[p].get(key) is not None else "-"


def lockstep_markdown(out: dict) -> str:
    """The table: per row DE/px and lockstep DE/px per pass, ratios against the first method of the
    same scene and shadows, GPU ms and floors per pass where measured."""
    latency = out.get("latency")
    lines = [f"DE evaluations per pixel and in lockstep (warps of {out.get('warp', 32)}), compute passes, "
             f"{' x '.join(map(str, out.get('size', [])))}, {out.get('device')}", ""]
    lines.append(f"Latency of one DE evaluation waiting for the last: {1e9 * latency['per_evaluation_s']:.1f} ns "
                 f"+ {1e9 * latency['per_iteration_s']:.1f} ns per iteration "
                 f"({1e9 * latency['saturated_s']:.1f} ns at {latency['saturated_iterations']:.0f} iterations)."
                 if latency else "No trusted GPU clock: no times, no floors.")
    lines += ["", "| scene | shadows | method | DE/px | lockstep DE/px | lane use | pass 1 | pass 2 | pass 3 "
                  "| DE ratio | lockstep ratio | GPU ms: pass 1 / 2 / 3 | floor ms: pass 1 / 2 / 3 | GPU ms ratio |",
              "|---" * 14 + "|"]
    bases = {}
    for row in out.get("rows", {}).values():
        base = bases.setdefault((row["scene"], row.get("look"), row["shadows"]), row)
        t, b = row["total"], base["total"]
        ms = " / ".join(_cell(row, p, "gpu_ms", ".3f") for p in PASSES)
        floor = " / ".join(_cell(row, p, "floor_ms", ".3f") for p in PASSES)
        ratio = f"{row['gpu_ms'] / base['gpu_ms']:.2f}x" if "gpu_ms" in row and "gpu_ms" in base else "-"
        scene = row["scene"] if row.get("look", "thesis") == "thesis" else f"{row['scene']} ({row['look']})"
        lines.append(f"| {scene} | {'on' if row['shadows'] else 'off'} | {row['method']} | {t['de_per_pixel']:.2f} "
                     f"| {t['lockstep_per_pixel']:.2f} | {t['de_per_pixel'] / t['lockstep_per_pixel']:.2f} "
                     + "".join(f"| {_cell(row, p, 'de_per_pixel')} / {_cell(row, p, 'lockstep_per_pixel')} "
                               for p in PASSES)
                     + f"| {t['de_per_pixel'] / b['de_per_pixel']:.2f}x "
                     f"| {t['lockstep_per_pixel'] / b['lockstep_per_pixel']:.2f}x | {ms} | {floor} | {ratio} |")
    return "\n".join(lines)
