"""Where accelerated shadow rays change the image (docs/shadow-bundles.md, docs/shadow-riding.md):
per view, the hit pixels that are darker and lighter with shadow bundles, with shadow rays riding
from the light, and with over-relaxed shadow rays (docs/shadow-relaxation.md), than with plain ones. Usage: python bench/bundles_diff.py [SIZE]"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.analysis.bench.methods import SHADOW_OMEGA  # noqa: E402
from app.gpu.context import describe, headless_context  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402
from app.model.params import load_scene  # noqa: E402


def main() -> int:
    size = int(sys.argv[1]) if len(sys.argv) > 1 else 960
    ctx = headless_context()
    print(f"accelerated shadow rays against plain ones, accel3, shadows on, thesis look, {size} x {size}, "
          f"{describe(ctx)}")
    renderers = {"plain": Renderer(ctx, size, size), "bundles": Renderer(ctx, size, size, shadow_bundles=True),
                 "riding": Renderer(ctx, size, size, accelerate_shadows=True),
                 "relaxed": Renderer(ctx, size, size, shadow_omega=SHADOW_OMEGA)}
    for name in ("front", "broccolis", "cave", "back"):
        s = load_scene(name)
        s = dataclasses.replace(s, width=size, height=size, method="accel", shadows=True, look=None,
                                params=dataclasses.replace(s.params, block=3))
        frames = {}
        for kind, r in renderers.items():
            r.render(s)
            frames[kind] = r.read()
        plain = frames["plain"]
        lum = lambda f: f.color[..., :3].sum(axis=-1)[plain.hit]
        for kind in ("bundles", "riding", "relaxed"):
            darker = int((lum(frames[kind]) < lum(plain) - 1e-4).sum())
            lighter = int((lum(frames[kind]) > lum(plain) + 1e-4).sum())
            print(f"{name}, {kind}: {darker} hit pixels darker, {lighter} lighter, of {int(plain.hit.sum())} "
                  f"({100.0 * (darker + lighter) / max(int(plain.hit.sum()), 1):.3f} % changed)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
