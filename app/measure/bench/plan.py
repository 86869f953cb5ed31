"""bench's command line checked before anything is measured: the scenes, methods, parameters and
sweep lists, the output files (never an existing one unless --replace) and what the plot needs,
and the number of steps the run will take."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from app.measure import metrics
from app.measure.bench.methods import (SHADOW_RAYS, Method, parse_methods, split_list, sweep_values, with_builds,
                                        with_looks)
from app.measure.bench.notes import SKIPS
from app.measure.bench import plot as plotting
from app.measure.bench.sweep import ERROR_METRICS
from app.measure.results import check_target
from app.errors import UserError
from app.gpu.renderer import DE_KINDS, PASS_TYPES
from app.model import shading
from app.model.look import LOOKS
from app.model.params import PARAMETERS, Scene, builtin_scenes, load_scene


#: the table's and the sweep's image size where --width / --height do not say
DEFAULT_SIZE = 960


@dataclass
class Plan:
    width: int
    height: int
    frames: int
    scenes: list[Scene]
    methods: list[Method]
    params: dict
    shadow_modes: list[bool]
    out: Path
    plot: Path | None = None
    markdown: Path | None = None     # a suite's measurement: the tables also go to this file
    alphas: list = field(default_factory=list)
    sweep_steps: list = field(default_factory=list)
    iterations: list = field(default_factory=list)
    steps: int = 0


def plan(args, default_scenes) -> Plan:
    width = DEFAULT_SIZE if args.width is None else args.width
    height = DEFAULT_SIZE if args.height is None else args.height
    if width < 1 or height < 1 or width > 16384 or height > 16384:
        raise UserError("--width and --height must be in [1, 16384]")
    frames = args.frames if args.frames is not None else (10 if args.sweep else 30)
    if frames < 1 or args.warmup < 1:
        raise UserError("--frames and --warmup must be at least 1")
    looks = None if args.looks is None else split_list(args.looks)
    if looks == []:
        raise UserError(f"--looks needs at least one look ({', '.join(LOOKS)})")
    scenes = with_looks([dataclasses.replace(s, **shading.overrides(args)) for s in _scenes(args.scenes)],  # --ao ...
                        looks)
    passes = args.passes or ("compute" if args.sweep else "fragment,compute")
    methods = with_builds(parse_methods(args.methods), _choices(passes, PASS_TYPES, "--passes"),
                          _choices(args.de, DE_KINDS, "--de"),
                          _choices(args.shadow_ray_kinds, SHADOW_RAYS, "--shadow-rays"))
    shadow_mode = args.shadows or ("on" if args.sweep else "both")
    pl = Plan(width, height, frames, scenes, methods, _param_overrides(args),
              {"both": [True, False], "on": [True], "off": [False]}[shadow_mode], out=Path("."))
    if args.sweep:
        _plan_sweep(args, pl)
    if args.flip and not metrics.flip_available():
        raise UserError("FLIP needs the package flip-evaluator (pip install flip-evaluator, or "
                        "pip install -e '.[bench]'); pass --no-flip to run without it")
    _plan_outputs(args, pl)
    pl.steps = (len(scenes) * (1 + len(pl.alphas) * len(pl.sweep_steps) * len(pl.iterations) * len(methods))
                if args.sweep else
                len(scenes) * (len(pl.shadow_modes) * (1 + len(methods)) + (len(SKIPS) if args.skips else 0))
                + int(args.ceiling))
    return pl


def _plan_sweep(args, pl: Plan) -> None:
    pl.alphas = sweep_values(args.sweep_alpha, "alpha", float)
    pl.sweep_steps = sweep_values(args.sweep_steps, "steps", int)
    pl.iterations = sweep_values(args.sweep_iterations, "iterations", int)
    if not (pl.alphas and pl.sweep_steps and pl.iterations):
        raise UserError("every --sweep-* list needs at least one value")
    if args.error in ("flip", "flip_lighting") and not args.flip:
        raise UserError(f"--error {args.error} needs FLIP; choose another --error or drop --no-flip")


def _plan_outputs(args, pl: Plan) -> None:
    from app.output.images import unique_path

    out = Path(args.out) if args.out is not None else \
        Path(unique_path(Path("."), "mandelbulb-bench", (".json", ".png")) + ".json")
    if out.suffix.lower() != ".json":
        raise UserError(f"--out must name a .json file, got {str(out)!r}")
    check_target(out, args.replace)
    pl.out = out
    if args.sweep and args.plot_enabled:
        plot = Path(args.plot) if args.plot is not None else out.with_suffix(".png")
        if plot.suffix.lower() != ".png":
            raise UserError(f"--plot must name a .png file, got {str(plot)!r}")
        check_target(plot, args.replace)
        plotting.pyplot()        # without matplotlib: say so now, not after measuring every setting
        pl.plot = plot


def flip_kinds(args) -> tuple[str, ...]:
    if not args.flip:
        return ()
    if args.sweep:   # only the FLIP that the error axis needs (FLIP dominates a sweep's CPU time)
        return tuple(k for k in metrics.FLIP_KINDS if k == ERROR_METRICS[args.error][0])
    return metrics.FLIP_KINDS


def _choices(text: str, allowed: tuple[str, ...], flag: str) -> list[str]:
    values = split_list(text)
    bad = [v for v in values if v not in allowed]
    if bad or not values:
        raise UserError(f"{flag} takes a comma-separated list of {', '.join(allowed)}, got {text!r}")
    return values


def _scenes(text: str) -> list[Scene]:
    names = split_list(text)
    if not names:
        raise UserError(f"--scenes needs at least one scene (built-in: {', '.join(builtin_scenes())})")
    return [load_scene(n) for n in names]


def _param_overrides(args) -> dict:
    out = {}
    for spec in PARAMETERS.values():
        v = getattr(args, spec.name, None)
        if spec.name != "block" and v is not None:
            out[spec.name] = spec.check(v)
    return out
