"""Frame times of the double build against the float build (issue 13), side by side in one process.

    python bench/double_gpu.py OUT_DIR [--size 960] [--big 3840x2160] [--frames 20] [--warmup 3]
                               [--steps times,big,tail]

`times`: at size x size with shadows, accel3 and classic, compute passes, the front view and the
zoom scenes (1e-6, 1e-9, 1e-12 from the surface): per view the float and the double build are
timed alternately, frame block by frame block, so both see the same clocks and temperature; the
ratio double / float is the issue's target (<= 4x). `big`: the same views at --big in double
(and float beside it), frames per second (target >= 60 at 3840 x 2160). `tail`: at the views where
float suffices (front, broccolis, cave), at size x size and at --big, float, double, and double with
every shadow step in double (no SHADOW_FLOAT_TAIL), timed alternately. GPU ms from the timer
queries (app/bench.time_frames), wall ms beside it. Writes OUT_DIR/double-STEP.json and .md.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.analysis.results import write_json
from app.model import zoom  # noqa: E402
from app.analysis.results import gpu_info  # noqa: E402
from app.gpu.frame_timing import time_alternately  # noqa: E402
from app.gpu.context import describe, headless_context  # noqa: E402
from app.model.params import load_scene  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402

VIEWS = ("front", *zoom.ZOOM_DEPTHS)


def views(width: int, height: int, method: str, block: int = 3, names=VIEWS):
    for name in names:
        s = load_scene(name)
        yield dataclasses.replace(s, width=width, height=height, method=method, shadows=True,
                                  params=dataclasses.replace(s.params, block=block))


def median_of_blocks(blocks: list[dict]) -> float:
    """The median of time_alternately's per-block medians (the upper one of an even count)."""
    ms = sorted(b["ms"]["median"] for b in blocks)
    return ms[len(ms) // 2]


def measure_pair(ctx, renderers, scene, frames: int, warmup: int, rounds: int = 2) -> dict:
    """float and double alternately, `rounds` blocks of frames each; medians over all blocks."""
    out = time_alternately(ctx, renderers, scene, frames, warmup, rounds)
    result = {}
    for precision in renderers:
        ms = median_of_blocks(out[precision])
        result[precision] = {"ms_median": ms, "fps": 1000.0 / ms if ms else None,
                             "blocks": out[precision], "clock": out[precision][0].get("ms_source")}
    if result["float"]["ms_median"] and result["double"]["ms_median"]:
        result["double_over_float"] = result["double"]["ms_median"] / result["float"]["ms_median"]
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("out_dir")
    ap.add_argument("--size", type=int, default=960)
    ap.add_argument("--big", default="3840x2160")
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--steps", default="times,big")
    args = ap.parse_args(argv)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    big = tuple(int(x) for x in args.big.lower().split("x"))
    ctx = headless_context()
    renderers = {p: Renderer(ctx, args.size, args.size, passes="compute", precision=p) for p in ("float", "double")}
    info = {"device": describe(ctx), "gpu": gpu_info(ctx)}
    for step in args.steps.split(","):
        started = time.perf_counter()
        rows, lines = [], []

        def save():   # after every row: a time cap's SIGTERM keeps what was measured
            write_json({**info, "step": step, "size": args.size, "big": big,
                        "seconds": time.perf_counter() - started, "rows": rows}, out / f"double-{step}.json")
            (out / f"double-{step}.md").write_text("\n".join(lines) + "\n")
        if step == "times":
            lines += [f"double against float, {args.size} x {args.size}, shadows on, compute passes, {info['device']}",
                      "", "At the zoom scenes float32 is broken (at 1e-9 and 1e-12 its eye rounds into the bulb "
                      "and every pixel stops at once), so the last column compares with float at the front view.",
                      "", "| view | method | float ms | double ms | double / float (target <= 4) | "
                      "double / float at front |", "|---|---|---|---|---|---|"]
            for method, block in (("accel", 3), ("classic", 3)):
                front_float = None
                for scene in views(args.size, args.size, method, block):
                    m = measure_pair(ctx, renderers, scene, args.frames, args.warmup)
                    label = f"{method}{block if method == 'accel' else ''}"
                    if scene.name == "front":
                        front_float = m["float"]["ms_median"]
                    m["double_over_front_float"] = m["double"]["ms_median"] / front_float if front_float else None
                    rows.append({"view": scene.name, "method": label, **m})
                    lines.append(f"| {scene.name} | {label} | {m['float']['ms_median']:.2f} | "
                                 f"{m['double']['ms_median']:.2f} | {m.get('double_over_float', float('nan')):.2f} | "
                                 f"{m['double_over_front_float'] or float('nan'):.2f} |")
                    print(lines[-1], flush=True)
                    save()
        elif step == "big":
            lines += [f"{big[0]} x {big[1]}, accel3, shadows on, compute passes, {info['device']}", "",
                      "| view | float ms | double ms | double fps (target >= 60) |", "|---|---|---|---|"]
            for scene in views(*big, "accel"):
                m = measure_pair(ctx, renderers, scene, max(4, args.frames // 2), 1)
                rows.append({"view": scene.name, "method": "accel3", "size": list(big), **m})
                lines.append(f"| {scene.name} | {m['float']['ms_median']:.2f} | {m['double']['ms_median']:.2f} | "
                             f"{m['double']['fps']:.1f} |")
                print(lines[-1], flush=True)
                save()
        elif step == "tail":
            lines += [f"double shadow rays with and without their float tail, accel3, shadows on, compute passes, "
                      f"{info['device']}", "", "| view | size | float ms | double ms | double, all-double shadow rays ms "
                      "| double / float | all-double / float |", "|---|---|---|---|---|---|---|"]
            builds = {**renderers, "all-double": Renderer(ctx, args.size, args.size, passes="compute", precision="double",
                                                          extra_defines={"SHADOW_FLOAT_TAIL": None})}
            for w, h in ((args.size, args.size), big):
                for scene in views(w, h, "accel", names=("front", "broccolis", "cave")):
                    timed = time_alternately(ctx, builds, scene, max(4, args.frames // 2), args.warmup)
                    ms = {k: median_of_blocks(v) for k, v in timed.items()}
                    rows.append({"view": scene.name, "size": [w, h], "ms": ms, "blocks": timed})
                    lines.append(f"| {scene.name} | {w} x {h} | {ms['float']:.3f} | {ms['double']:.3f} | {ms['all-double']:.3f} "
                                 f"| {ms['double'] / ms['float']:.2f} | {ms['all-double'] / ms['float']:.2f} |")
                    print(lines[-1], flush=True)
                    save()
            builds["all-double"].release()
        else:
            print(f"unknown step {step!r}", file=sys.stderr)
            return 2
        save()
    for r in renderers.values():
        r.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())
