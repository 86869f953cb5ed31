"""The fractals a scene can select (scene key `fractal`): each is a shader file
shaders/fractals/NAME.glsl (the passes include it through shaders/fractal.glsl) and, on the CPU,
its float64 DE (navigation, camera paths, tests) and the bounding radii the renderer sets as
uniforms (the bounding skip of march.glsl needs the set's ball).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from app.reference import de as bulb
from app.reference import mandelbox

DEFAULT = "mandelbulb"


@dataclass(frozen=True)
class Fractal:
    name: str
    de: Callable          # (points (..., 3), RenderParams) -> float64 distance estimates
    radii: Callable       # RenderParams -> {uniform name: value} of the bounding radii


# the Mandelbulb's entries look app/reference/de.py up at each call (tests patch its radii)
FRACTALS = {
    "mandelbulb": Fractal("mandelbulb", lambda pos, p: bulb.de(pos, p.power, p.iterations, p.bailout),
                          lambda p: bulb.radii(p.power, p.bailout)),
    "mandelbox": Fractal("mandelbox", lambda pos, p: mandelbox.de(pos, p.iterations), lambda p: mandelbox.radii()),
}


def cpu_de(fractal: str, pos, params) -> np.ndarray:
    return FRACTALS[fractal].de(np.asarray(pos, dtype=np.float64), params)


def radii(fractal: str, params) -> dict[str, float]:
    return FRACTALS[fractal].radii(params)
