"""What a render leaves on the CPU: the frame read back, and the layout of pass 1's SSBO."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.reference.riding import ring_count


def accel_dtype(block: int) -> np.dtype:
    """numpy mirror of `struct RayAccelerationData` in shaders/accel_data.glsl (std430: 4-byte scalars,
    arrays of scalars at stride 4, struct alignment 4)."""
    n = ring_count(block)
    return np.dtype([("riding_distance", "<f4", (n,)), ("riding_steps", "<u4", (n,))])


@dataclass
class Frame:
    """A rendered image read back to the CPU; row 0 is the top row of the image."""
    color: np.ndarray   # (H, W, 4) float32, RGB in [0, 1], A = 1 on the bulb, 0 on the background
    depth: np.ndarray   # (H, W) float32: distance along the unit ray from the eye to the hit; +inf on a miss
    steps: np.ndarray   # (H, W) float32: march step count (DE evaluations of the view ray)
    timings_ms: dict[str, float] = field(default_factory=dict)
    de_evaluations: dict[str, int] = field(default_factory=dict)   # per pass, counting builds only
    de_iterations: dict[str, int] = field(default_factory=dict)    # the fractal map's iterations in them

    @property
    def hit(self) -> np.ndarray:
        return np.isfinite(self.depth)
