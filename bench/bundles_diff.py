"""Where accelerated shadow rays change the image (docs/shadow-bundles.md, docs/shadow-riding.md):
per view, the hit pixels that are darker and lighter with shadow bundles, with shadow rays riding
from the light, and with over-relaxed shadow rays (docs/shadow-relaxation.md), than with plain ones,
and the share of the plain image's lit pixels (light 0 not shadowed) that an acceleration darkens. Usage: python bench/bundles_diff.py [SIZE]"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.analysis.bench.methods import shadow_ray_options  # noqa: E402
from app.gpu.context import describe, headless_context  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402
from app.model.params import load_scene  # noqa: E402


def main() -> int:
    size = int(sys.argv[1]) if len(sys.argv) > 1 else 960
    ctx = headless_context()
    print(f"accelerated shadow rays against plain ones, accel3, shadows on, thesis look, {size} x {size}, "
          f"{describe(ctx)}")
    renderers = {k: Renderer(ctx, size, size, **shadow_ray_options(k)) for k in ("plain", "bundles", "riding", "relaxed")}
    for name in ("front", "broccolis", "cave", "back"):
        s = load_scene(name)
        s = dataclasses.replace(s, width=size, height=size, method="accel", shadows=True, look=None,
                                params=dataclasses.replace(s.params, block=3))
        frames = {}
        for kind, r in renderers.items():
            r.render(s)
            frames[kind] = r.read()
        plain = frames["plain"]
        unshadowed = renderers["plain"]
        unshadowed.render(dataclasses.replace(s, shadows=False))
        off = unshadowed.read()
        lum = lambda f: f.color[..., :3].sum(axis=-1)[plain.hit]
        lit = lum(plain) >= lum(off) - 1e-4      # light 0 reaches the pixel in the plain image
        for kind in ("bundles", "riding", "relaxed"):
            darker = lum(frames[kind]) < lum(plain) - 1e-4
            lighter = lum(frames[kind]) > lum(plain) + 1e-4
            print(f"{name}, {kind}: {int(darker.sum())} hit pixels darker, {int(lighter.sum())} lighter, of "
                  f"{int(plain.hit.sum())}; {int(darker[lit].sum())} of {int(lit.sum())} lit pixels darker "
                  f"({100.0 * darker[lit].mean():.3f} % of lit pixels changed)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
