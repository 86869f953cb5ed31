"""Where shadow bundles change the image (docs/shadow-bundles.md): per view, the hit pixels that
are darker and lighter with bundles than with plain shadow rays. Usage: python bench/bundles_diff.py [SIZE]"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.gpu.context import describe, headless_context  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402
from app.model.params import load_scene  # noqa: E402


def main() -> int:
    size = int(sys.argv[1]) if len(sys.argv) > 1 else 960
    ctx = headless_context()
    print(f"shadow bundles against plain shadow rays, accel3, shadows on, thesis look, {size} x {size}, {describe(ctx)}")
    renderers = {b: Renderer(ctx, size, size, shadow_bundles=b) for b in (False, True)}
    for name in ("front", "broccolis", "cave", "back"):
        s = load_scene(name)
        s = dataclasses.replace(s, width=size, height=size, method="accel", shadows=True, look=None,
                                params=dataclasses.replace(s.params, block=3))
        frames = {}
        for b, r in renderers.items():
            r.render(s)
            frames[b] = r.read()
        plain, bundled = frames[False], frames[True]
        lum = lambda f: f.color[..., :3].sum(axis=-1)[plain.hit]
        darker = int((lum(bundled) < lum(plain) - 1e-4).sum())
        lighter = int((lum(bundled) > lum(plain) + 1e-4).sum())
        print(f"{name}: {darker} hit pixels darker, {lighter} lighter, of {int(plain.hit.sum())}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
