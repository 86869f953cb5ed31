"""Why fewer DE evaluations need not mean less GPU time: the work a GPU does in lockstep, and the
longest chain of evaluations a pass must wait for.

A GPU runs a compute shader's invocations in warps of 32 that step together: a warp's march takes as
many DE evaluations as its slowest lane, and its other lanes wait. So a pass costs the sum over warps
of 32 x (the warp's most evaluations), not the sum over lanes. This script counts both, per pass,
for classic and accel3 in compute passes at the benchmark views, from each invocation's own count
(the counting build's slots). The pixel passes run in 8 x 8 work groups, pass 1 in 8 x 16 groups of
blocks; with invocations numbered row by row (x fastest), a warp of 32 is 8 wide and 4 high in
either. Warps of 32 are NVIDIA's (AMD's are 32 or 64): the layout is the renderer's, the warp
width an assumption, stated in the output.

"lockstep DE/px" is that sum divided by the pixels; "lane use" is DE/px over lockstep DE/px (1: no
lane ever waits). The ratio of accel3's lockstep count to classic's is what the GPU time ratio
would be if every warp's time were its evaluations; the passes whose grids this script does not
model (the shadow riders' and bundles') are counted as plain sums.

Where the GPU clock is trusted it also times each configuration (GPU ms per pass, median of 10
frames) and gives each pass's floor: its longest invocation's evaluations and iterations at the
latency of one DE evaluation that waits for the last (app/gpu/ceiling.py de_latency). No pass can
finish before its longest march does, however many SMs are idle.

With --refill-model it also gives pass 2's lockstep count under refill: lanes that take the next ray
of their work group as soon as theirs ends (a model: each group of REFILL_GROUP lanes owns a run of
8 x 4 pixel blocks, about rays / REFILL_LANES per lane; its lanes take its first rays, then a free
lane the next one, and each of its two warps runs until its last lane is done; a ray costs its
evaluations, nothing for the hand-over). A shader that did this was measured 1.4-2.9x slower than
the grid pass on an H200 (docs/march-variants.md), so the model is an upper bound on what refill
can give.

Usage: python bench/lockstep_counts.py OUT.json [SIZE] [--refill-model] > OUT.md
"""
import heapq
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.analysis.bench.methods import configure, parse_methods  # noqa: E402
from app.analysis.results import write_json  # noqa: E402
from app.gpu.ceiling import de_latency  # noqa: E402
from app.gpu.context import describe, headless_context  # noqa: E402
from app.gpu.frame_timing import time_frames  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402
from app.model.params import load_scene  # noqa: E402

WARP = (8, 4)   # 32 invocations of an 8-wide work group, numbered x fastest
REFILL_GROUP = 64       # the refill model's lanes per work group
REFILL_LANES = 1 << 17  # and about how many lanes a dispatch has


def refill_split(width: int, height: int) -> tuple[int, int]:
    """(rays, rays per work group) of the refill model: rays are the image's 8 x 4 blocks of 32
    pixels; each group takes a multiple of REFILL_GROUP, at least one ray per lane."""
    rays = math.ceil(width / 8) * math.ceil(height / 4) * 32
    return rays, REFILL_GROUP * max(1, rays // REFILL_LANES)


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


def refill_lockstep(counts: np.ndarray, width: int, height: int, per_group: int | None = None) -> int:
    """The lockstep evaluations of pass 2 under refill (the model in the docstring), with
    refill_split's rays per work group unless per_group is given."""
    rays = warp_blocks(counts, width, height).reshape(-1)      # the rays in 8 x 4 blocks, row by row
    per_group = per_group or refill_split(width, height)[1]
    warp = WARP[0] * WARP[1]
    total = 0
    for start in range(0, len(rays), per_group):
        group = rays[start:start + per_group].tolist()
        done = group[:REFILL_GROUP] + [0] * (REFILL_GROUP - len(group[:REFILL_GROUP]))   # lane k's first ray: k
        lanes = [(t, k) for k, t in enumerate(done)]
        heapq.heapify(lanes)
        for cost in group[REFILL_GROUP:]:
            t, k = heapq.heappop(lanes)
            done[k] = t + cost
            heapq.heappush(lanes, (t + cost, k))
        total += sum(warp * max(done[w:w + warp]) for w in range(0, REFILL_GROUP, warp))
    return total


def pass_grid(name: str, width: int, height: int, block: int) -> tuple[int, int] | None:
    """The invocation grid of a pass whose slots are numbered row by row; None for one not modelled."""
    if name in ("pass2", "pass3"):
        return width, height
    if name == "pass1":
        return math.ceil(width / block), math.ceil(height / block)
    return None


def measure(renderer: Renderer, scene, size: int, block: int, latency: dict | None = None,
            refill_model: bool = False) -> dict:
    """Per pass: DE/px, lockstep DE/px, with a latency probe the floor (ms) of its longest march, and
    with refill_model pass 2's lockstep DE/px under refill."""
    renderer.render(scene)
    pixels = size * size
    out = {}
    for name, slots in renderer.counter.slots.items():
        evaluations, iterations = slots[:, 0], slots[:, 1]
        grid = pass_grid(name, size, size, block)
        total = int(evaluations.sum(dtype=np.uint64))
        out[name] = {"de_per_pixel": total / pixels,
                     "lockstep_per_pixel": (lockstep(evaluations, *grid) if grid else total) / pixels}
        if latency is not None:
            chain = latency["per_evaluation_s"] * evaluations + latency["per_iteration_s"] * iterations.astype(np.float64)
            out[name]["floor_ms"] = 1e3 * float(chain.max())
        if refill_model and name == "pass2":
            out[name]["refill_lockstep_per_pixel"] = refill_lockstep(evaluations, size, size) / pixels
    out["total"] = {k: sum(v[k] for v in out.values()) for k in ("de_per_pixel", "lockstep_per_pixel")}
    return out


def cell(row: dict, p: str, key: str, fmt: str = ".2f") -> str:
    return format(row[p][key], fmt) if p in row and row[p].get(key) is not None else "-"


def main() -> int:
    args = [a for a in sys.argv[1:] if a != "--refill-model"]
    refill_model = "--refill-model" in sys.argv
    out_path = args[0]
    size = int(args[1]) if len(args) > 1 else 960
    ctx = headless_context(0)
    counting = Renderer(ctx, size, size, count_de_evaluations=True)
    counting.counter.keep_slots = True
    timed = Renderer(ctx, size, size)
    classic, accel3 = parse_methods("classic,accel3")
    latency = de_latency(ctx, load_scene("front"))
    print(f"DE evaluations per pixel and in lockstep (warps of {WARP[0] * WARP[1]}), compute passes, "
          f"{size} x {size}, {describe(ctx)}\n")
    if latency:
        print(f"Latency of one DE evaluation waiting for the last: {1e9 * latency['per_evaluation_s']:.1f} ns "
              f"+ {1e9 * latency['per_iteration_s']:.1f} ns per iteration "
              f"({1e9 * latency['saturated_s']:.1f} ns at {latency['saturated_iterations']:.0f} iterations).\n")
    else:
        print("No trusted GPU clock: no times, no floors.\n")
    print("| scene | shadows | method | DE/px | lockstep DE/px | lane use | pass 1 | pass 2 | pass 3 "
          "| DE ratio | lockstep ratio | GPU ms: pass 1 / 2 / 3 | floor ms: pass 1 / 2 / 3 | GPU ms ratio "
          "| pass 2 lockstep with refill (model) |")
    print("|---" * 15 + "|")
    out = {"size": size, "warp": WARP[0] * WARP[1], "gpu": describe(ctx), "latency": latency, "rows": {}}
    for name in ("front", "broccolis", "cave", "back"):
        for shadows in (False, True):
            base = None
            for method in (classic, accel3):
                scene = configure(load_scene(name), method, shadows, size, size)
                row = measure(counting, scene, size, scene.params.block, latency, refill_model)
                timing = time_frames(ctx, timed, scene, frames=10, warmup=3) if latency else None
                if timing and timing["ms_source"] == "gpu":
                    row["gpu_ms"] = timing["ms"]["median"]
                    for p, s in timing["passes_ms"].items():
                        row.setdefault(p, {})["gpu_ms"] = s["median"]
                out["rows"][f"{name} {'on' if shadows else 'off'} {method.label}"] = row
                base = base or row
                t = row["total"]
                ms = " / ".join(cell(row, p, "gpu_ms", ".3f") for p in PASSES)
                floor = " / ".join(cell(row, p, "floor_ms", ".3f") for p in PASSES)
                ratio = f"{row['gpu_ms'] / base['gpu_ms']:.2f}x" if "gpu_ms" in row and "gpu_ms" in base else "-"
                print(f"| {name} | {'on' if shadows else 'off'} | {method.label} | {t['de_per_pixel']:.2f} "
                      f"| {t['lockstep_per_pixel']:.2f} | {t['de_per_pixel'] / t['lockstep_per_pixel']:.2f} "
                      + "".join(f"| {cell(row, p, 'de_per_pixel')} / {cell(row, p, 'lockstep_per_pixel')} " for p in PASSES)
                      + f"| {t['de_per_pixel'] / base['total']['de_per_pixel']:.2f}x "
                      f"| {t['lockstep_per_pixel'] / base['total']['lockstep_per_pixel']:.2f}x | {ms} | {floor} | {ratio} "
                      f"| {cell(row, 'pass2', 'refill_lockstep_per_pixel')} |",
                      flush=True)
    counting.release()
    timed.release()
    write_json(out, out_path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
