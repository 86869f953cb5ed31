"""This GPU's float32 depth noise: its depth error against the float64 march of app/reference/precision.py
at deep zooms, which the precision warnings of bench and stress use in place of the exact-arithmetic bound."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from app.gpu.renderer import Renderer
from app.model import camera as cam
from app.model.params import Camera, RenderParams, load_scene
from app.reference.precision import FRONT_CENTRE_SURFACE, march_float64


def measure_depth_noise(ctx, *, size: int = 32) -> float:
    """Median absolute depth error (world units) of this GPU's float32 render against the float64
    march, at deep zooms onto the front view's centre surface point (0.01 and 0.001 away)."""
    base = load_scene("front")
    c = base.camera
    f = cam.normalize(np.subtract(c.target, c.eye))
    surface = np.asarray(FRONT_CENTRE_SURFACE)
    errors = []
    r = Renderer(ctx, size, size)      # one renderer (and one compile) for both distances
    try:
        for delta in (1e-2, 1e-3):
            eye = surface - delta * f
            scene = dataclasses.replace(base, camera=Camera(eye=tuple(eye), target=tuple(surface), up=c.up,
                                                            fov=c.fov), params=RenderParams(steps=300),
                                        method="classic", shadows=False, width=size, height=size)
            r.render(scene)
            frame = r.read()
            ref, _ = march_float64(scene)
            both = np.isfinite(ref) & np.isfinite(frame.depth)
            errors.append(np.abs(frame.depth[both].astype(np.float64) - ref[both]))
    finally:
        r.release()
    err = np.concatenate(errors)
    return float(np.median(err)) if err.size else math.inf
