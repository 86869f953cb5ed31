"""`mandelbulb bench`'s flags (the command line of app/measure/bench/cli.py, and what a suite's
table and sweep measurements are parsed with)."""

from __future__ import annotations

from app.measure.bench.methods import LOOK_FEATURES, method_variants
from app.measure.bench.sweep import ERROR_METRICS, SWEEP_ALPHA, SWEEP_ITERATIONS, SWEEP_STEPS
from app.gpu.precision_choice import add_precision_argument
from app.model import shading
from app.model.look import DEFAULT_LOOK, LOOKS
from app.model.params import PARAMETERS

DEFAULT_SCENES = ("front", "broccolis", "cave", "back")


def add_arguments(parser) -> None:
    parser.add_argument("--scenes", default=",".join(DEFAULT_SCENES),
                        help="comma-separated built-in scene names or .json scene files")
    parser.add_argument("--methods", default=",".join(m.label for m in method_variants()),
                        help="comma-separated methods (classic, accel3, accel5; accel3@0.75: accel3 riding in "
                             "balls of 0.75 DE)")
    parser.add_argument("--shadows", choices=("both", "on", "off"), default=None,
                        help="shadow settings to run (default: both; a sweep: on)")
    parser.add_argument("--looks", default=None,
                        help=f"comma-separated looks to run side by side: a preset ({', '.join(LOOKS)}; "
                             f"{DEFAULT_LOOK} is what render and view use) with any of +{', +'.join(LOOK_FEATURES)} "
                             f"(thesis+srgb; default: each scene's own look, the thesis look for the built-in scenes)")
    parser.add_argument("--width", type=int, default=None,
                        help="image width in pixels (default 960; with --suite: every measurement's)")
    parser.add_argument("--height", type=int, default=None,
                        help="image height in pixels (default 960; with --suite: every measurement's)")
    for spec in PARAMETERS.values():
        if spec.name == "block":
            continue   # part of the method
        parser.add_argument("--" + spec.name.replace("_", "-"), dest=spec.name, metavar=spec.kind.__name__.upper(),
                            help=f"override the scenes' {spec.name} [{spec.low}..{spec.high}]")
    parser.add_argument("--frames", type=int, default=None,
                        help="timed frames per configuration (default 30; sweep 10; with --suite: every "
                             "measurement's frames)")
    parser.add_argument("--resolution", type=int, default=None,
                        help="with --suite: every mesh measurement's grid points per side (a smoke run)")
    parser.add_argument("--warmup", type=int, default=3, help="untimed frames first (default 3, at least 1)")
    parser.add_argument("--passes", default=None,
                        help="pass types of passes 2 and 3 to run side by side (fragment, compute; default: "
                             "both, a sweep: compute)")
    parser.add_argument("--de", default="auto",
                        help="DE kinds to run side by side (auto: trig-free for integer powers; trig: Listing "
                             "2.1's trigonometry; default auto)")
    parser.add_argument("--shadow-rays", dest="shadow_ray_kinds", default=shading.DEFAULT_SHADOW_RAYS,
                        help="light 1's shadow rays to run side by side (plain: each on its own; shared: a "
                             f"leader's per 3 x 3 group of pixels; default {shading.DEFAULT_SHADOW_RAYS})")
    parser.add_argument("--no-ceiling", dest="ceiling", action="store_false",
                        help="table mode: skip the DE-throughput probe (the ceiling the frames are compared with)")
    parser.add_argument("--no-skips", dest="skips", action="store_false", help="table mode: omit the skip timings")
    parser.add_argument("--no-flip", dest="flip", action="store_false", help="do not compute FLIP")
    parser.add_argument("--sweep", action="store_true", help="sweep alpha, steps, iterations and methods")
    parser.add_argument("--sweep-alpha", default=",".join(map(str, SWEEP_ALPHA)), help="alphas to sweep")
    parser.add_argument("--sweep-steps", default=",".join(map(str, SWEEP_STEPS)), help="max steps to sweep")
    parser.add_argument("--sweep-iterations", default=",".join(map(str, SWEEP_ITERATIONS)), help="iterations to sweep")
    parser.add_argument("--error", choices=tuple(ERROR_METRICS), default="flip_lighting",
                        help="sweep: the error axis (default flip_lighting: FLIP with AO divided out)")
    parser.add_argument("--cost", choices=("time", "de"), default="time",
                        help="sweep: the cost axis, GPU ms or DE evaluations per pixel (no GPU clock needed)")
    parser.add_argument("--plot", help="sweep: PNG plot path (default: the JSON's name with .png)")
    parser.add_argument("--no-plot", dest="plot_enabled", action="store_false", help="sweep: no plot")
    parser.add_argument("--out", help="JSON results file (default: mandelbulb-bench-NNN.json here, a new name); "
                                      "with --suite the results folder, which must not exist (default: "
                                      "bench/results/DATE-GPU, with -2, -3 ... where that exists)")
    parser.add_argument("--replace", action="store_true", help="allow --out (and --plot) to overwrite a file")
    parser.add_argument("--gpu", type=int, default=0, help="EGL device index of the GPU to render on")
    parser.add_argument("--suite", metavar="NAME",
                        help="run a declared suite of measurements into one results folder (--list-suites)")
    parser.add_argument("--list-suites", action="store_true", help="list the suites, one line each, and exit")
    parser.add_argument("--only", metavar="NAME[,NAME]",
                        help="with --suite: run only these of its measurements, in the suite's order (to run one "
                             "again)")
    parser.add_argument("--pack", metavar="FILE.tgz",
                        help="with --suite: also pack the results folder into this archive (a new file), "
                             "after every measurement")
    parser.add_argument("--commit", help="with --suite: the commit measured, for the manifest (default: "
                                         "$MANDELBULB_COMMIT, else git rev-parse HEAD, else unknown)")
    parser.add_argument("--check", metavar="DIR",
                        help="print every target against the results folder DIR: met, missed by how far, "
                             "or not measured")
    add_precision_argument(parser)
    shading.add_arguments(parser)      # --ao, --exhausted, --refine-hits: override every scene's
