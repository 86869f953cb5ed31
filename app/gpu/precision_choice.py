"""The precision of a render (issue 13): the choice, its compile-time defines, its one-line refusals.

`--precision float|double|auto` (render, view, bench). `double` compiles the shaders with
PRECISION_DOUBLE (shaders/precision.glsl): the eye is a double uniform, and hit points, the
march's ray parameter, the DE and the normal's finite differences are double; directions, the
riding test and shading stay float (docs/double-precision.md derives which steps need double).
`auto` renders in double exactly where app/reference/precision.py's check says float32 runs out,
else float, so the image is the float image wherever float suffices.

Double needs the trig-free DE of an integer power of the Mandelbulb (GLSL has no double acos,
atan, pow, sin, cos): a non-integer power, or another fractal, in double is refused with one line
(`ParameterError`). The zoom scenes are app/model/zoom.py, the viewer's state app/view/deep_zoom.py,
the stress cases app/measure/stress_deep.py.
"""

from __future__ import annotations

import numpy as np

from app.gpu.specialisation import de_defines
from app.model.fractals import DEFAULT as DEFAULT_FRACTAL
from app.model.params import ParameterError, Scene

PRECISIONS = ("float", "double", "auto")
#: warn once the depth error reaches this fraction of a pixel (app/reference/precision.py's MAX_DEPTH_ERROR_PX)
MAX_DEPTH_ERROR_PX = 0.5
#: the depth noise of the double build in ulps of |p|: one, the rounding of a hit point eye + t dir
#: (the double DE itself is good to 0.04 ulps of |p| median, 0.13 at the 99th percentile, 1e-11 from
#: the surface on llvmpipe against an 80-bit evaluation; docs/double-precision.md)
DOUBLE_NOISE_ULPS = 1.0


def add_precision_argument(p) -> None:
    """--precision (render, view, bench)."""
    p.add_argument("--precision", choices=PRECISIONS, default="auto",
                   help="float32, double (deep zooms; the Mandelbulb of an integer power only) or auto "
                        "(default): double exactly where float32 runs out at this view")


#: a double build's shadow rays march in float once their hit threshold is this many float ulps of
#: |origin| (shaders/shadow_march.glsl, docs/double-precision.md)
SHADOW_FLOAT_TAIL_ULPS = 1024


def precision_defines(precision: str, de_defines: dict) -> dict:
    """Compile-time defines of a precision (part of every program's cache key). Refuses double
    without an integer power (de_defines lacks POWER_INTEGER) or for another fractal than the
    Mandelbulb (de_defines names FRACTAL: shaders/fractals/mandelbox.glsl is float only)."""
    if precision not in ("float", "double"):
        raise ValueError(f"precision must be 'float' or 'double' here, got {precision!r}")
    if precision == "double" and "FRACTAL" in de_defines:
        raise ParameterError(f"double precision is for the Mandelbulb only; the {de_defines['FRACTAL']} "
                             "renders in float only (--precision float)")
    if precision == "double" and "POWER_INTEGER" not in de_defines:
        raise ParameterError("double precision needs an integer --power (its DE is trig-free); a "
                             "non-integer power renders in float only (--precision float)")
    if precision == "float":
        return {"PRECISION_DOUBLE": False}
    return {"PRECISION_DOUBLE": True, "SHADOW_FLOAT_TAIL": SHADOW_FLOAT_TAIL_ULPS}


def double_possible(scene: Scene) -> bool:
    """Whether this scene can render in double: the Mandelbulb of an integer power."""
    return scene.fractal == DEFAULT_FRACTAL and float(scene.params.power).is_integer()


def check_double_supported(scene: Scene) -> None:
    """The one-line refusal of precision_defines, before any GL work."""
    precision_defines("double", de_defines(scene))


def float64_ulp(x: float) -> float:
    return float(np.spacing(np.float64(max(abs(float(x)), np.finfo(np.float64).tiny))))


def resolution_limit(scene: Scene, precision: str) -> float:
    """The surface distance below which `precision` cannot resolve this view (exact arithmetic for
    float, as app/reference/precision.py; DOUBLE_NOISE_ULPS ulps of the world coordinates for double)."""
    from app.reference import precision as pr
    if precision == "float":
        return pr.resolution_limit(scene)
    n = DOUBLE_NOISE_ULPS * float64_ulp(max(float(np.linalg.norm(scene.camera.eye)), 0.5))
    return max(n / (MAX_DEPTH_ERROR_PX * pr.pixel_angle(scene)), n / scene.params.alpha)


def float_runs_out(scene: Scene) -> bool:
    """app/reference/precision.py's check: float32 cannot resolve this view (the eye inside the set is no
    matter of precision: every pixel hits at 0 either way)."""
    from app.reference.precision import check_precision
    warning = check_precision(scene)
    return warning is not None and not warning.startswith("the eye is inside")


def choose_precision(scene: Scene, requested: str) -> str:
    """'float' or 'double' for a requested PRECISIONS value: auto is double exactly where the
    float32 check warns, and only for an integer power (else float, with the float warning)."""
    if requested not in PRECISIONS:
        raise ParameterError(f"--precision must be one of {', '.join(PRECISIONS)}, got {requested!r}")
    if requested == "double":
        check_double_supported(scene)
        return "double"
    if requested == "auto" and double_possible(scene) and float_runs_out(scene):
        return "double"
    return "float"


def precision_message(scene: Scene, used: str) -> str | None:
    """One sentence for stderr naming the precision in use and the depth it resolves, where it
    matters: float where float runs out, double wherever it is used. None where float suffices."""
    from app.reference.precision import check_precision, nearest_surface
    if used == "float":
        warning = check_precision(scene)
        if warning is None or warning.startswith("the eye is inside"):
            return warning
        extra = (f"; --precision double resolves it down to {resolution_limit(scene, 'double'):.2g}"
                 if double_possible(scene) else
                 "; double precision needs the Mandelbulb of an integer --power")
        return f"{warning} (precision float32 resolves this view down to {resolution_limit(scene, 'float'):.2g}{extra})"
    t = nearest_surface(scene)
    if t == 0.0:
        return check_precision(scene)          # the eye inside the set: no matter of precision
    limit = resolution_limit(scene, "double")
    if t < limit:
        return (f"double precision runs out at this zoom too: the nearest surface is {t:.3g} away, "
                f"double resolves this view down to {limit:.2g} from the surface")
    return (f"precision double: the nearest surface is {t:.3g} away, float32 resolves this view down "
            f"to {resolution_limit(scene, 'float'):.2g}, double down to {limit:.2g}")
