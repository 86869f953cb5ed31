"""Issue 10's DE-evaluation targets by count, which needs no GPU clock: DE evaluations per pixel
(all passes) of the four scenes at 960 x 960 for classic with plain shadow rays and accel3 with
each shadow-ray acceleration (and relaxed rays with bundles), shadows on and off, as a ratio to classic (targets: <= 0.4x without
shadows, <= 0.5x with shadows accelerated).

Usage: python bench/shadow_rays_counts.py OUT.json [SIZE] > OUT.md
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.analysis.bench.measure import de_per_pixel  # noqa: E402
from app.analysis.bench.methods import configure, parse_methods, shadow_ray_options  # noqa: E402
from app.analysis.results import write_json  # noqa: E402
from app.gpu.context import describe, headless_context  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402
from app.model.params import load_scene  # noqa: E402

BUILDS = {**{k: shadow_ray_options(k) for k in ("plain", "relaxed", "bundles")},
          "both": {**shadow_ray_options("relaxed"), **shadow_ray_options("bundles")}}
ACCELERATED = ("accel3", "accel3 relaxed", "accel3 bundles", "accel3 both")


def main() -> int:
    out_path = sys.argv[1]
    size = int(sys.argv[2]) if len(sys.argv) > 2 else 960
    ctx = headless_context(0)
    renderers = {k: Renderer(ctx, size, size, count_de_evaluations=True, **kw) for k, kw in BUILDS.items()}
    classic, accel3 = parse_methods("classic,accel3")
    print(f"DE evaluations per pixel, {size} x {size}, {describe(ctx)}\n")
    print("| scene | shadows | classic | accel3 | accel3 / classic | accel3 relaxed | ratio | accel3 bundles | ratio "
          "| accel3 relaxed + bundles | ratio |")
    print("|---" * 11 + "|")
    out = {}
    for name in ("front", "broccolis", "cave", "back"):
        scene = load_scene(name)
        for shadows in (False, True):
            row = {}
            for label, method, build in (("classic", classic, "plain"), ("accel3", accel3, "plain"),
                                         ("accel3 relaxed", accel3, "relaxed"), ("accel3 bundles", accel3, "bundles"),
                                         ("accel3 both", accel3, "both")):
                if not shadows and build != "plain":
                    continue
                r = renderers[build]
                r.render(configure(scene, method, shadows, size, size))
                row[label] = de_per_pixel(r.read().de_evaluations, size, size)["total"]
            out[f"{name} shadows {'on' if shadows else 'off'}"] = row
            c = row["classic"]
            cells = [f"{row[k]:.2f} | {row[k] / c:.2f}x" if k in row else "- | -"
                     for k in ACCELERATED]
            print(f"| {name} | {'on' if shadows else 'off'} | {c:.2f} | " + " | ".join(cells) + " |", flush=True)
    write_json(out, out_path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
