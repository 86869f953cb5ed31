"""What tests share besides fixtures (tests/conftest.py): the repository's root, built-in scenes at test
size, and a one-shot render. Tests import it as `helpers` (pytest puts tests/ on sys.path for conftest)."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from app.gpu.renderer import Renderer
from app.model.params import RenderParams, Scene, load_scene

#: the repository's top folder
ROOT = Path(__file__).resolve().parent.parent
#: golden-image tolerances (OpenImageIO's compare): a pixel fails beyond this difference, an image
#: beyond this percentage of failed pixels
FAIL_THRESHOLD = 4 / 255
FAIL_PERCENT = 1.0


def run_cli(*args, cwd=None):
    """The real console entry point in a subprocess: what a user sees, tracebacks included."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "app", *args], capture_output=True, text=True,
                          cwd=cwd or ROOT, env=env, timeout=300)


def linear_to_srgb(c):
    """The sRGB transfer function (IEC 61966-2-1) on linear values in [0, 1]."""
    c = np.clip(c, 0.0, 1.0)
    return np.where(c >= 0.0031308, 1.055 * c ** (1 / 2.4) - 0.055, 12.92 * c)


def small_scene(name="front", size=(48, 48), **overrides) -> Scene:
    """A built-in scene at test size, with overrides for its parameters and any other Scene field."""
    scene = load_scene(name)
    params = {f: getattr(scene.params, f) for f in RenderParams.__dataclass_fields__}
    params.update({k: overrides.pop(k) for k in list(overrides) if k in params})
    camera = overrides.pop("camera", scene.camera)
    small = Scene(name=scene.name, camera=camera, lights=scene.lights, params=RenderParams(**params),
                  method=overrides.pop("method", scene.method), shadows=overrides.pop("shadows", scene.shadows),
                  width=size[0], height=size[1], fractal=scene.fractal)
    return dataclasses.replace(small, **overrides)


def render(ctx, scene: Scene, **kwargs):
    r = Renderer(ctx, scene.width, scene.height, **kwargs)
    try:
        r.render(scene)
        return r.read()
    finally:
        r.release()
