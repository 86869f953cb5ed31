"""The renderer's build options, declared once: what every program a Renderer compiles is built with,
besides its scene. A RenderOptions is frozen and hashable, and it is part of every program's cache key
(app/gpu/pass_programs.py): a change of option (the viewer's precision, say) is a new value, and the
programs it needs are compiled once and then kept beside the others.

The shader defines each option sets are in docs/shader-defines.md (app/gpu/shader_defines.py).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from app.gpu.specialisation import DE_KINDS

#: how passes 2 and 3 run: full-screen fragment passes (the thesis' design) or compute passes
PASS_TYPES = ("fragment", "compute")
#: the precisions a renderer builds; `--precision auto` is resolved to one of them by its caller
#: (app/gpu/precision_choice.py)
BUILD_PRECISIONS = ("float", "double")


@dataclass(frozen=True)
class RenderOptions:
    #: passes 2 and 3 as full-screen fragment passes (the thesis' design) or as compute passes
    passes: str = "compute"
    #: the DE's power map: trig-free where the power is an integer ("auto") or always Listing 2.1's trig
    de: str = "auto"
    #: the fractal's iteration count compiled in (ITERATIONS) instead of read from a uniform
    fixed_iterations: bool = True
    #: positions, ray parameters and the DE in float32 or double (PRECISION_DOUBLE, the deep zooms')
    precision: str = "float"
    #: benchmark builds: every pass counts its DE evaluations and iterations per pixel (COUNT_DE_EVALUATIONS)
    count_de_evaluations: bool = False
    #: more defines for every program, as (name, value) pairs sorted by name (the bench's DISABLE_*_SKIP)
    extra_defines: tuple[tuple[str, object], ...] = ()

    def __post_init__(self):
        if self.passes not in PASS_TYPES:
            raise ValueError(f"passes must be one of {PASS_TYPES}, got {self.passes!r}")
        if self.de not in DE_KINDS:
            raise ValueError(f"de must be one of {DE_KINDS}, got {self.de!r}")
        if self.precision not in BUILD_PRECISIONS:
            raise ValueError(f"precision must be one of {BUILD_PRECISIONS}, got {self.precision!r}")
        for name in ("fixed_iterations", "count_de_evaluations"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        extra = self.extra_defines
        pairs = extra.items() if isinstance(extra, dict) else (extra or ())
        object.__setattr__(self, "extra_defines", tuple(sorted((str(k), v) for k, v in pairs)))

    def defines(self) -> dict:
        """The defines these options add to every program, beyond those of its pass and scene."""
        out = dict(self.extra_defines)
        if self.count_de_evaluations:
            out["COUNT_DE_EVALUATIONS"] = True
        return out


#: the names of RenderOptions' fields: Renderer takes each as a keyword argument
OPTION_NAMES = tuple(f.name for f in fields(RenderOptions))
