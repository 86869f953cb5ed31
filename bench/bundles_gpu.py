"""Shadow bundles against plain shadow rays (docs/shadow-bundles.md), timed alternately in one
process so that both see the same clocks: accel3, shadows on, compute passes, thesis look.

    python bench/bundles_gpu.py OUT_DIR [--size 960] [--big 3840x2160] [--frames 20]

Views: the four benchmark scenes in float, the front view and the zoom scenes (1e-6, 1e-9, 1e-12)
in double, at --size square, then the zoom scenes and cave at --big. Per row: GPU ms per pass of
both builds, DE evaluations per pixel of both (a counting build), and the share of hit pixels whose
colour changed. Writes OUT_DIR/bundles.json and bundles.md (after every row).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.analysis.results import gpu_info, write_json  # noqa: E402
from app.gpu.context import describe, headless_context  # noqa: E402
from app.gpu.frame_timing import time_alternately  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402
from app.model import zoom  # noqa: E402
from app.model.params import load_scene  # noqa: E402

BUILDS = ("plain", "bundles")


def scene_at(name: str, width: int, height: int):
    s = load_scene(name)
    return dataclasses.replace(s, width=width, height=height, method="accel", shadows=True, look=None,
                               params=dataclasses.replace(s.params, block=3))


class Builds:
    """The plain and bundled renderers per precision, timing and counting, made once and resized
    per view, so that no view compiles again what an earlier one compiled."""

    def __init__(self, ctx):
        self.ctx, self._made = ctx, {}

    def get(self, precision: str, build: str, counting: bool = False) -> Renderer:
        key = (precision, build, counting)
        if key not in self._made:
            self._made[key] = Renderer(self.ctx, 16, 16, precision=precision, shadow_bundles=build == "bundles",
                                       count_de_evaluations=counting)
        return self._made[key]


def measure(ctx, builds: Builds, scene, precision: str, frames: int, rounds: int = 2) -> dict:
    timed = {b: builds.get(precision, b) for b in BUILDS}
    blocks = time_alternately(ctx, timed, scene, frames, 2, rounds)   # the same clocks for both
    row = {"view": scene.name, "precision": precision, "size": [scene.width, scene.height]}
    frames_of = {}
    for b, r in timed.items():
        ms = sorted(x["ms"]["median"] for x in blocks[b])[rounds // 2]
        passes = {k: float(np.median([x["passes_ms"][k]["median"] for x in blocks[b]]))
                  for k in blocks[b][0].get("passes_ms", {})}
        frames_of[b] = r.read()
        counter = builds.get(precision, b, counting=True)
        counter.resize(scene.width, scene.height)
        counter.render(scene)
        counts = counter.read().de_evaluations
        row[b] = {"ms": ms, "passes_ms": passes, "blocks": blocks[b],
                  "de_per_pixel": {k: v / (scene.width * scene.height) for k, v in counts.items()}}
    hit = frames_of["plain"].hit
    changed = np.abs(frames_of["bundles"].color - frames_of["plain"].color).max(axis=-1) > 1e-4
    row["changed_pct_of_hits"] = 100.0 * float(changed[hit].mean()) if hit.any() else 0.0
    row["bundles_over_plain"] = row["bundles"]["ms"] / row["plain"]["ms"] if row["plain"]["ms"] else None
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("out_dir")
    ap.add_argument("--size", type=int, default=960)
    ap.add_argument("--big", default="3840x2160")
    ap.add_argument("--frames", type=int, default=20)
    args = ap.parse_args(argv)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    big = tuple(int(x) for x in args.big.lower().split("x"))
    ctx = headless_context()
    info = {"device": describe(ctx), "gpu": gpu_info(ctx)}
    plan = [(n, "float", (args.size, args.size)) for n in ("front", "broccolis", "cave", "back")]
    plan += [(n, "double", (args.size, args.size)) for n in ("front", *zoom.ZOOM_DEPTHS)]
    plan += [(n, "double", big) for n in zoom.ZOOM_DEPTHS] + [("cave", "float", big)]
    rows = []
    lines = [f"Shadow bundles against plain shadow rays, accel3, shadows on, compute passes, {info['device']}", "",
             "| view | precision | size | plain ms (pass 3) | bundles ms (bundle + pass 3) | bundles / plain | "
             "pass 3 + bundle DE/px, plain -> bundles | hit pixels changed |", "|---|---|---|---|---|---|---|---|"]
    started = time.perf_counter()
    builds = Builds(ctx)
    for name, precision, (w, h) in plan:
        row = measure(ctx, builds, scene_at(name, w, h), precision, args.frames if w * h <= 2_000_000 else 6)
        rows.append(row)
        p, b = row["plain"], row["bundles"]
        de = lambda x: x["de_per_pixel"].get("pass3", 0.0) + x["de_per_pixel"].get("bundle", 0.0)
        lines.append(f"| {name} | {precision} | {w} x {h} | {p['ms']:.2f} ({p['passes_ms'].get('pass3', 0):.2f}) | "
                     f"{b['ms']:.2f} ({b['passes_ms'].get('bundle', 0):.2f} + {b['passes_ms'].get('pass3', 0):.2f}) | "
                     f"{row['bundles_over_plain']:.3f} | {de(p):.1f} -> {de(b):.1f} | {row['changed_pct_of_hits']:.2f} % |")
        print(lines[-1], flush=True)
        write_json({**info, "seconds": time.perf_counter() - started, "rows": rows}, out / "bundles.json")
        (out / "bundles.md").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
