"""Where float32 runs out (deep zooms), and a float64 reference march on the CPU to show it.

The renderer works in float32. A hit point p = eye + t dir is then known only to the rounding
of the world coordinates, one ulp = 2^-23 |p| / 2 .. 2^-23 |p| (|p| ~ |eye| when the surface is
near), and the DE at p carries the error of the GPU's built-ins (pow, acos, atan, sin, cos) on top.
Call that absolute depth noise `n` (world units). Two things then break:

1. The pixel footprint at the nearest surface, t * pixel_angle (pixel_angle = 2 tan(fov/2) / H,
   world units per unit distance), shrinks below the depth noise: neighbouring pixels' hit points
   are no longer told apart, depth (and with it the 4-tap normal, whose offset is that footprint)
   is noise at the pixel scale. Measured (tests/reference/test_precision.py, and `mandelbulb stress`), the
   median depth error of a float32 render against a float64 march is about n / (t pixel_angle)
   pixels; the check warns once that exceeds half a pixel: t * pixel_angle < 2 n.
2. The hit threshold alpha * t (Eq. 5.4) falls below the noise: the stop test compares rounding
   noise with rounding noise, and rays stop at random or run out of steps (measured: the hit mask
   of such views differs from the float64 march's on 10% of the pixels and more). The check
   warns when alpha * t < n.

With IEEE float32 arithmetic (n = one ulp of |p|, about 6e-8 near the bulb, which is what numpy's
float32 march gives) at 960 x 960, fov 45 deg, alpha 0.001, case 1 decides: the view stops being
resolvable once the nearest visible surface is closer than about 1.4e-4 world units, a zoom of
about 13,000x from the front view (nearest surface 1.85 away); at 7680 x 4320 that is 6.2e-4
(about 3,000x). A GPU whose built-ins are less exact reaches it sooner: on Mesa's llvmpipe the
DE is only good to about 1e-5 and the measured depth noise is about 1e-4 world units, so at
960 x 960 views nearer than about 0.2 already have half-pixel depth noise. `measure_depth_noise`
(app/measure/depth_noise.py) measures n for the GPU at hand, and `mandelbulb stress` reports the resulting zoom limit.
"""

from __future__ import annotations


import numpy as np

from app.model import camera as cam
from app.model import fractals
from app.reference.de import march_rays
from app.model.params import Scene

#: warn once the expected depth error reaches this fraction of a pixel footprint (case 1)
MAX_DEPTH_ERROR_PX = 0.5
#: probe grid (per side) of float64 rays used to find the nearest visible surface
PROBE_GRID = 9


def float32_ulp(x: float) -> float:
    """Spacing of float32 numbers at |x| (world units)."""
    x = abs(float(x))
    return float(np.spacing(np.float32(max(x, np.finfo(np.float32).tiny))))


def march_float64(scene: Scene, width: int | None = None, height: int | None = None,
                  i=None, j=None, *, max_batch: int = 65536) -> tuple[np.ndarray, np.ndarray]:
    """The classic march (shaders/march.glsl, Eq. 5.4) of pixel rays in float64 on the CPU.

    Pixels (i, j) in the README's convention (any shape, may be fractional), all of a
    width x height image by default. Returns (depth, steps): depth = +inf where the ray missed.
    """
    width = width or scene.width
    height = height or scene.height
    c, p = scene.camera, scene.params
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, width, height, i, j)
    shape = dirs.shape[:-1]
    dirs = dirs.reshape(-1, 3)
    depth = np.empty(len(dirs))
    steps = np.empty(len(dirs))
    eye = np.asarray(c.eye, np.float64)
    for k in range(0, len(dirs), max_batch):
        depth[k:k + max_batch], steps[k:k + max_batch] = march_rays(eye, dirs[k:k + max_batch], p)
    return depth.reshape(shape), steps.reshape(shape)


def nearest_surface(scene: Scene) -> float:
    """Distance from the eye to the nearest visible surface: the nearest float64 hit over a
    PROBE_GRID^2 grid of the image's rays; DE(eye) (a lower bound) where none of them hits;
    0 where the eye is inside the set."""
    c, p = scene.camera, scene.params
    d_eye = float(fractals.cpu_de(scene.fractal, c.eye, p))
    if d_eye <= 0.0:
        return 0.0
    if scene.fractal != fractals.DEFAULT:     # the float64 march below is the Mandelbulb's
        return d_eye
    g = (np.arange(PROBE_GRID) + 0.5) / PROBE_GRID
    i = g[None, :] * scene.width - 0.5 + 0.0 * g[:, None]
    j = g[:, None] * scene.height - 0.5 + 0.0 * g[None, :]
    depth, _ = march_float64(scene, i=i, j=j)
    hits = depth[np.isfinite(depth)]
    return float(hits.min()) if hits.size else d_eye


def pixel_angle(scene: Scene) -> float:
    """Pixel footprint per unit distance (the shader's uPixelAngle)."""
    return float(cam.pixel_angle(scene.camera.fov, scene.height))


def depth_noise(scene: Scene, t: float, measured: float | None = None) -> float:
    """The depth noise n at distance t: one float32 ulp of the world coordinates there, or the
    GPU's measured noise (`measure_depth_noise`) where that is larger."""
    p = np.asarray(scene.camera.eye, np.float64)
    n = float32_ulp(max(float(np.linalg.norm(p)) + t, 0.5))   # surface points have |p| >= ~0.5
    return max(n, measured or 0.0)


def resolution_limit(scene: Scene, measured_noise: float | None = None) -> float:
    """The nearest-surface distance (world units) below which this view's size, fov and alpha can
    no longer be resolved in float32 (the larger of the two bounds in the module docstring)."""
    n = depth_noise(scene, 0.0, measured_noise)
    return max(n / (MAX_DEPTH_ERROR_PX * pixel_angle(scene)), n / scene.params.alpha)


#: float32's ulp at x is at most x times this (a 24-bit significand)
FLOAT32_RELATIVE_ULP = 2.0 ** -23


def resolved_beyond(scene: Scene, t: float, measured_noise: float | None = None) -> bool:
    """Whether both tests of check_precision pass for every nearest surface at least t away, so that
    a lower bound on that distance (DE at the eye) settles the check without marching. Each test
    compares a side linear in t (the footprint t x pixel angle, the threshold alpha t) with the depth
    noise, which is at most max(measured, 2^-23 max(|eye| + t, 0.5)): where the linear side grows
    faster than that bound and exceeds it at t, it exceeds it beyond t too."""
    eye = float(np.linalg.norm(np.asarray(scene.camera.eye, np.float64)))
    noise = max(measured_noise or 0.0, FLOAT32_RELATIVE_ULP * max(eye + t, 0.5))
    footprint = pixel_angle(scene)
    return (footprint > FLOAT32_RELATIVE_ULP / MAX_DEPTH_ERROR_PX and t * footprint >= noise / MAX_DEPTH_ERROR_PX
            and scene.params.alpha > FLOAT32_RELATIVE_ULP and scene.params.alpha * t >= noise)


def check_precision(scene: Scene, measured_noise: float | None = None) -> str | None:
    """One warning sentence where float32 cannot resolve this view (or the eye is inside the set),
    else None. `measured_noise`: the GPU's depth noise from `measure_depth_noise`; None assumes
    exact float32 arithmetic (one ulp), which no GPU beats, so a warning then always holds.
    A view whose DE at the eye already passes (resolved_beyond) needs no march: a camera path's
    frames are checked one by one."""
    d_eye = float(fractals.cpu_de(scene.fractal, scene.camera.eye, scene.params))
    if d_eye > 0.0 and resolved_beyond(scene, d_eye, measured_noise):
        return None
    t = nearest_surface(scene)
    if t == 0.0:
        return ("the eye is inside the Mandelbulb (DE <= 0 there): every pixel hits at distance 0; "
                "move the eye out (e.g. --eye 0,-2.6,0.8)")
    n = depth_noise(scene, t, measured_noise)
    footprint = t * pixel_angle(scene)
    if footprint < n / MAX_DEPTH_ERROR_PX:
        return (f"float32 runs out at this zoom: the nearest surface is {t:.3g} away, where a pixel spans "
                f"{footprint:.2g} world units but hit points are only known to {n:.2g}, so the image "
                f"is depth noise; stay farther than {resolution_limit(scene, measured_noise):.2g} from "
                f"the surface, or use a smaller image or a wider --fov")
    if scene.params.alpha * t < n:
        return (f"float32 runs out at this zoom: the hit threshold alpha * t = {scene.params.alpha * t:.2g} "
                f"is below the rounding noise {n:.2g} of the world coordinates; raise --alpha to at "
                f"least {n / t:.2g} or move back")
    return None


#: a surface point (float64 DE 2e-10) on the front view's centre ray (the first sign change of the
#: DE along it, bisected), |p| = 0.868
FRONT_CENTRE_SURFACE = (0.0, -0.8295655, 0.25422169)
