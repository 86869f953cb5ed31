"""Iterations of the fractal's map per pixel, per pass, for accel3 at the benchmark views with shadows
off and on: a count of work, the same on any GPU (made on llvmpipe), and with a GPU's ceiling (the
probe's iterations per second, `bench` JSON `ceiling.auto.ceiling_iterations`) the fastest each frame
could run: its iterations at that rate. Where even that exceeds a frame budget, the budget needs fewer
iterations, not faster passes.

Usage: python bench/iteration_counts.py OUT.json [WIDTH HEIGHT [CEILING_IT_PER_S [BUDGET_MS]]] > OUT.md
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.analysis.bench.measure import de_per_pixel  # noqa: E402
from app.analysis.bench.methods import configure, parse_methods  # noqa: E402
from app.analysis.results import write_json  # noqa: E402
from app.gpu.context import describe, headless_context  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402
from app.model.params import load_scene  # noqa: E402

SCENES = ("front", "broccolis", "cave", "back")


def main() -> int:
    if len(sys.argv) < 2:
        sys.stderr.write(__doc__)
        return 2
    out_path = sys.argv[1]
    width, height = (int(sys.argv[2]), int(sys.argv[3])) if len(sys.argv) > 3 else (3840, 2160)
    ceiling = float(sys.argv[4]) if len(sys.argv) > 4 else None
    budget = float(sys.argv[5]) if len(sys.argv) > 5 else 2.0
    ctx = headless_context(0)
    renderer = Renderer(ctx, width, height, count_de_evaluations=True)
    (accel3,) = parse_methods("accel3")
    pixels = width * height
    at = (f", at {ceiling / 1e9:.1f} G iterations/s" if ceiling else "")
    print(f"Iterations of the map per pixel, per pass, accel3, compute passes, {width} x {height}, "
          f"{describe(ctx)}{at}\n")
    print("| scene | shadows | DE/px | iterations/px: pass 1 / 2 / 3 | total | ms at the ceiling | "
          f"vs {budget:g} ms |")
    print("|---|---|---|---|---|---|---|")
    rows = {}
    for name in SCENES:
        for shadows in (False, True):
            renderer.render(configure(load_scene(name), accel3, shadows, width, height))
            frame = renderer.read()
            it = {k: v / pixels for k, v in frame.de_iterations.items()}
            total = sum(it.values())
            de = de_per_pixel(frame.de_evaluations, width, height)
            ms = 1e3 * total * pixels / ceiling if ceiling else None
            rows[f"{name} {'on' if shadows else 'off'}"] = {"de_per_pixel": de, "iterations_per_pixel": it,
                                                           "iterations_total": total, "ms_at_ceiling": ms}
            passes = " / ".join(f"{it.get(p, 0.0):.1f}" for p in ("pass1", "pass2", "pass3"))
            print(f"| {name} | {'on' if shadows else 'off'} | {de['total']:.2f} | {passes} | {total:.1f} | "
                  f"{'-' if ms is None else f'{ms:.2f}'} | {'-' if ms is None else f'{ms / budget:.2f}x'} |",
                  flush=True)
    write_json({"size": [width, height], "gpu": describe(ctx), "ceiling_iterations": ceiling,
                "budget_ms": budget, "rows": rows}, out_path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
