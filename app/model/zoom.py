"""The deep-zoom scenes (zoom-6, zoom-9, zoom-12; app/model/scenes/): the front view's
camera moved along its own view ray to `depth` world units in front of the surface point on that ray
(`front_surface_point`, the DE's zero found by float64 bisection of app/reference/de.py's DE), looking
at it."""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np

from app.model import camera as cam
from app.model.params import Camera, Scene, load_scene

#: the zoom scenes' depths (world units from the surface along the view ray), by name
ZOOM_DEPTHS = {"zoom-6": 1e-6, "zoom-9": 1e-9, "zoom-12": 1e-12}


@lru_cache(maxsize=4)
def front_surface_point(iterations: int = 10) -> tuple[float, ...]:
    """The first zero of app/reference/de.py's DE (power 8, bailout 2) on the front view's centre ray, by
    float64 bisection to the last bit: the point where the ray enters the bulb."""
    from app.reference.de import de
    front = load_scene("front")
    eye = np.asarray(front.camera.eye, np.float64)
    f = cam.normalize(np.subtract(front.camera.target, front.camera.eye))
    d = lambda t: float(de(eye + t * f, 8.0, iterations, 2.0))   # noqa: E731
    t = 0.0
    for _ in range(10000):                      # march in to where the DE is tiny
        step = d(t)
        if step < 1e-9:
            break
        t += step
    lo, hi = t, t
    while d(hi) > 0.0:                          # a point inside, just beyond
        hi += max(1e-9, 2.0 * (hi - lo))
    while d(lo) <= 0.0:
        lo -= 1e-9
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        lo, hi = (mid, hi) if d(mid) > 0.0 else (lo, mid)
    return tuple(float(x) for x in eye + lo * f)


def zoom_scene(depth: float, width: int = 960, height: int = 960, iterations: int | None = None,
               **overrides) -> Scene:
    """The front view moved to `depth` world units in front of its centre surface point, looking at
    it (same direction, fov, lights and parameters as the front view; `iterations`: the surface, and
    the render, of that many iterations instead of the front view's)."""
    front = load_scene("front")
    if iterations is not None:
        front = dataclasses.replace(front, params=dataclasses.replace(front.params, iterations=iterations))
    f = cam.normalize(np.subtract(front.camera.target, front.camera.eye))
    s = np.asarray(front_surface_point(front.params.iterations))
    eye = s - depth * f
    name = next((k for k, v in ZOOM_DEPTHS.items() if v == depth), f"zoom-{depth:g}")
    scene = dataclasses.replace(front, name=name, description=f"the front view {depth:g} from its surface",
                                camera=Camera(eye=tuple(eye), target=tuple(s), up=front.camera.up,
                                              fov=front.camera.fov),
                                width=width, height=height)
    return dataclasses.replace(scene, **overrides)
