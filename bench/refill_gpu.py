"""GPU time of pass 2 with and without refill (Renderer(refill=True), shaders/march_refill.comp),
side by side: classic and accel3, compute passes, the four benchmark views, shadows off and on at
SIZE x SIZE, shadows on at 3840 x 2160; the two builds timed alternately, block by block (the same clocks).
Each configuration is first rendered once by both builds and the march and colour images compared
(`same image`: bit for bit, as tests/test_refill.py checks on llvmpipe; this GPU's compiler may
contract the two shaders' arithmetic differently), then timed: ms per pass and frame.

Usage: python bench/refill_gpu.py OUT.json [SIZE] [FRAMES] > OUT.md
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.analysis.bench.methods import configure, parse_methods  # noqa: E402
from app.analysis.results import gpu_info, write_json  # noqa: E402
from app.gpu.context import describe, headless_context  # noqa: E402
from app.gpu.frame_timing import time_alternately  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402
from app.model.params import load_scene  # noqa: E402
import numpy as np  # noqa: E402


def median(values):
    values = sorted(v for v in values if v is not None)
    return values[len(values) // 2] if values else None


def main() -> int:
    out_path = sys.argv[1]
    size = int(sys.argv[2]) if len(sys.argv) > 2 else 960
    frames = int(sys.argv[3]) if len(sys.argv) > 3 else 10
    ctx = headless_context(0)
    builds = {k: Renderer(ctx, size, size, refill=k == "refill") for k in ("grid", "refill")}
    print(f"pass 2 with and without refill, compute passes, {describe(ctx)}, median of {frames} frames, "
          "the two builds alternately\n")
    print("| size | scene | shadows | method | same image | pass 2 ms | with refill | ratio | frame ms | with refill "
          "| ratio |")
    print("|---" * 11 + "|")
    rows = []
    big = (3840, 2160) if size > 64 else (size + 8, size // 2)   # a small run checks the script
    for w, h in ((size, size), big):
        for name in ("front", "broccolis", "cave", "back"):
            for shadows in ((False, True) if (w, h) == (size, size) else (True,)):
                for method in parse_methods("classic,accel3"):
                    scene = configure(load_scene(name), method, shadows, w, h)
                    images = []
                    for b in builds.values():
                        b.render(scene)
                        f = b.read()
                        images.append((f.depth, f.color, f.hit))
                    same = all(np.array_equal(x, y, equal_nan=True) for x, y in zip(*images))
                    timed = time_alternately(ctx, builds, scene, frames, 3, rounds=1)
                    ms = {k: {"frame": median(b["ms"]["median"] for b in v),
                              "pass2": median(b["passes_ms"].get("pass2", {}).get("median") for b in v),
                              "clock": v[0]["ms_source"]} for k, v in timed.items()}
                    rows.append({"size": [w, h], "scene": name, "shadows": shadows, "method": method.label,
                                 "same_image": same, "ms": ms})
                    g, r = ms["grid"], ms["refill"]
                    ratio = lambda a, b: f"{b / a:.2f}" if a and b else "-"
                    fmt = lambda x: f"{x:.3f}" if x is not None else "-"
                    print(f"| {w} x {h} | {name} | {'on' if shadows else 'off'} | {method.label} | {'yes' if same else 'NO'} "
                          f"| {fmt(g['pass2'])} "
                          f"| {fmt(r['pass2'])} | {ratio(g['pass2'], r['pass2'])} | {fmt(g['frame'])} | {fmt(r['frame'])} "
                          f"| {ratio(g['frame'], r['frame'])} |", flush=True)
                    write_json({"device": describe(ctx), "gpu": gpu_info(ctx), "frames": frames, "rows": rows}, out_path)
    for r in builds.values():
        r.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())
