"""The one declaration of every render parameter: `PARAMETERS`, with its thesis name (section 5.5),
default, range and a one-line meaning. The CLI flags, the README table, validation, the shader
uniforms and `RenderParams` (its fields and their defaults) all come from this table, so a reader
can follow e.g. alpha from `--alpha` to `uAlpha` in shaders/march.glsl through this file alone, and
a default changed here changes it everywhere (the built-in scene files store only what differs).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass


METHODS = ("classic", "accel")


BLOCK_SIZES = (3, 5)


class ParameterError(ValueError):
    """A user-supplied value is unusable; the message is one sentence meant for the user."""


@dataclass(frozen=True)
class Parameter:
    name: str          # Python / scene-file / CLI name
    thesis_name: str   # name in the thesis (section 5.5), or ours where it has none
    kind: type         # int or float
    default: float
    low: float
    high: float
    meaning: str
    uniform: str | None = None   # shader uniform that carries it (None: a #define or CPU-side)

    def check(self, value):
        """The value (a number, or a flag's text) as `kind`, in range; else ParameterError."""
        span = f"[{self.low}, {self.high}]"
        if isinstance(value, bool):       # JSON true is a Python int: never a number here
            raise ParameterError(f"{self.name} must be a number in {span}, got {short_repr(value)}")
        try:
            v = self.kind(value)
        except (TypeError, ValueError, OverflowError):   # OverflowError: int(inf) from a JSON Infinity
            raise ParameterError(f"{self.name} must be a number in {span}, got {short_repr(value)}") from None
        try:
            integral = self.kind is not int or float(value) == v
        except OverflowError:             # an integer too large for a float: out of range below
            integral = True
        if not integral:
            raise ParameterError(f"{self.name} must be an integer in {span}, got {short_repr(value)}")
        if not (self.low <= v <= self.high) or (isinstance(v, float) and not math.isfinite(v)):
            raise ParameterError(f"{self.name} must be in {span}, got {short_repr(value)}")
        return v


PARAMETERS: dict[str, Parameter] = {p.name: p for p in [
    Parameter("steps", "FRACTAL_MAX_RAY_STEPS", int, 50, 1, 1000,
              "maximum ray-march steps (DE evaluations) per view ray; what a ray out of steps shows: --exhausted",
              "uMaxSteps"),
    Parameter("iterations", "FRACTAL_MAX_ITERATIONS", int, 10, 1, 64,
              "iterations of z -> z^p + c inside the distance estimator", "uIterations"),
    Parameter("alpha", "FRACTAL_EPSILON_ALPHA", float, 0.001, 1e-6, 0.1,
              "hit threshold per unit distance: a ray stops where DE < alpha * distance from the eye (Eq. 5.4)",
              "uAlpha"),
    Parameter("shadow_alpha", "SHADOW_EPSILON_ALPHA", float, 0.05, 1e-6, 0.5,
              "alpha of the shadow rays, per unit distance from the shaded point", "uShadowAlpha"),
    Parameter("block", "ACCELERATION_BLOCK_SIZE", int, 3, 3, 5,
              "side of the acceleration block in pixels (3 or 5); one primary ray per block", None),
    Parameter("power", "Power", float, 8.0, 2.0, 16.0,
              "exponent p of the Mandelbulb z -> z^p + c (Listing 2.1)", "uPower"),
    Parameter("bailout", "Bailout", float, 2.0, 2.0, 64.0,
              "escape radius of the iteration in the distance estimator (at least the far radius, at most "
              "10^(18/power) where float32 would overflow: app/reference/de.py escape_radius)", None),
    Parameter("riding_factor", "(ours)", float, 0.8, 0.5, 1.0,
              "accel: secondary rays ride in balls of radius riding_factor x DE; below 1 allows for the DE "
              "over-estimating near the set (fewer rays pass thin features, fewer evaluations saved)",
              "uRidingFactor"),
]}


#: Compute work-group of pass 1 (thesis: THREADS_PER_BLOCK_WIDTH x HEIGHT, fastest 8 x 16).
WORK_GROUP = (8, 16)


#: Compute work-group of the per-pixel compute passes (2 and 3): square, so neighbouring rays share it.
PIXEL_WORK_GROUP = (8, 8)


def short_repr(value, limit: int = 60) -> str:
    """repr() of a user's value, shortened to one readable line."""
    try:
        text = repr(value)
    except RecursionError:
        return "a deeply nested value"
    return text if len(text) <= limit else text[:limit - 25] + " ... " + text[-20:]


def parameter_table_markdown() -> str:
    """The README's parameter table, generated from PARAMETERS (tests/test_docs.py keeps them in sync)."""
    rows = ["| flag | thesis name | default | range | meaning |", "|---|---|---|---|---|"]
    for p in PARAMETERS.values():
        rows.append(f"| `--{p.name.replace('_', '-')}` | {p.thesis_name} | {p.default} | {p.low} .. {p.high} "
                    f"| {p.meaning} |")
    return "\n".join(rows)


def _check_render_params(self):
    for f in dataclasses.fields(self):
        setattr(self, f.name, PARAMETERS[f.name].check(getattr(self, f.name)))
    if self.block not in BLOCK_SIZES:
        raise ParameterError(f"block must be 3 or 5, got {self.block}")


#: the render parameters of a scene: one field per entry of PARAMETERS, in its order, defaulting to
#: its default, each value checked against its range (a dataclass made from the table, not a second
#: declaration of it)
RenderParams = dataclasses.make_dataclass(
    "RenderParams", [(p.name, p.kind, dataclasses.field(default=p.kind(p.default))) for p in PARAMETERS.values()],
    namespace={"__post_init__": _check_render_params,
               "__doc__": "Render parameters: one field per entry of PARAMETERS, defaulting to its default."})
RenderParams.__module__ = __name__      # pickled by reference (Ray tasks), like a class statement

def uniform_values(params) -> dict:
    """The shader uniforms that carry `params` (a RenderParams): {uniform name: value}."""
    return {spec.uniform: getattr(params, spec.name) for spec in PARAMETERS.values() if spec.uniform}

def bound_radius(power: float) -> float:
    """Radius of a ball that contains the power-p Mandelbulb (for p > 1).

    If |c| = R > 2^(1/(p-1)) then |z2| >= R^p - R = R (R^(p-1) - 1) > R and by induction
    |z_n| grows geometrically, so c escapes (|z^p| = |z|^p holds for the bulb's power map, so
    the Mandelbrot argument carries over unchanged).
    """
    return 2.0 ** (1.0 / (power - 1.0))
