"""`mandelbulb bench`: GPU time against error, for the thesis' Table 6.1 and for parameter sweeps.

Table mode (the default) reproduces Table 6.1: scenes x shadows on/off x methods (`classic`,
`accel3`, `accel5`: accel with a 3x3 or 5x5 block; a method added to params.METHODS appears by
itself) at 960 x 960 unless told otherwise. Per configuration:

- GPU time per frame and per pass from GL timer queries: `--warmup` frames (default 3) first, then
  the median of `--frames` frames (default 30) with their quartiles and min..max; frames per second
  (1000 / median ms); speedup against `classic` of the same scene and shadows, from the same run.
- DE evaluations per pixel, from a separate render of a counting build (COUNT_DE_EVALUATIONS;
  its atomics would perturb the clock, so it is never timed). The counting build's image is
  checked to equal the timed one.
- Error against the reference render (`reference_params`: the same camera, lights, shadows and
  size, `classic`, alpha / 10, shadow alpha / 10, 1000 steps, max(20, 2 x iterations) iterations)
  and of each other method against `classic` at the same settings (the artefact the
  acceleration itself adds): `app.metrics`.
- The skips of issue 3, each timed with and without in the same run (`SKIPS`).

Sweep mode (`--sweep`) varies alpha, max steps, iterations and the methods (the block size is part
of the method) over every given scene, prints the time-against-error table with the Pareto-optimal
settings marked, says whether the shipped defaults lie on that front, and writes a PNG plot (one
curve per method; needs matplotlib).

Output: a markdown table on stdout, every number in a JSON file (`--out`; never overwritten
unless `--replace`), a progress line on stderr.
"""

from __future__ import annotations

import datetime
import signal
import sys

from app.measure.bench import report
from app.measure.bench.measure import Bench
from app.measure.bench.methods import configure, method_variants
from app.measure.bench.plan import Plan, flip_kinds, plan
from app.measure.bench.sweep import ERROR_METRICS, SWEEP_ALPHA, SWEEP_ITERATIONS, SWEEP_STEPS, run_sweep
from app.measure.bench.table import add_ceiling_fractions, measure_ceiling, run_table
from app.gpu.precision_choice import add_precision_argument, choose_precision
from app.model import shading
from app.model.params import PARAMETERS
from app.progress import Steps

DEFAULT_SCENES = ("front", "broccolis", "cave", "back")


# -- CLI -------------------------------------------------------------------------------------------
def add_arguments(parser) -> None:
    parser.add_argument("--scenes", default=",".join(DEFAULT_SCENES),
                        help="comma-separated built-in scene names or .json scene files")
    parser.add_argument("--methods", default=",".join(m.label for m in method_variants()),
                        help="comma-separated methods (classic, accel3, accel5; accel3@0.75: accel3 riding in "
                             "balls of 0.75 DE)")
    parser.add_argument("--shadows", choices=("both", "on", "off"), default=None,
                        help="shadow settings to run (default: both; a sweep: on)")
    parser.add_argument("--width", type=int, default=960, help="image width in pixels (default 960)")
    parser.add_argument("--height", type=int, default=960, help="image height in pixels (default 960)")
    for spec in PARAMETERS.values():
        if spec.name == "block":
            continue   # part of the method
        parser.add_argument("--" + spec.name.replace("_", "-"), dest=spec.name, metavar=spec.kind.__name__.upper(),
                            help=f"override the scenes' {spec.name} [{spec.low}..{spec.high}]")
    parser.add_argument("--frames", type=int, default=None, help="timed frames per configuration (default 30; sweep 10)")
    parser.add_argument("--warmup", type=int, default=3, help="untimed frames first (default 3, at least 1)")
    parser.add_argument("--passes", default=None,
                        help="pass types of passes 2 and 3 to run side by side (fragment, compute; default: "
                             "both, a sweep: compute)")
    parser.add_argument("--de", default="auto",
                        help="DE kinds to run side by side (auto: trig-free for integer powers; trig: Listing "
                             "2.1's trigonometry; default auto)")
    parser.add_argument("--relaxation", default="none",
                        help="march step rules to run side by side (none: plain steps; keinert: "
                             "over-relaxation with fallback; ban: automatic step relaxation; default none)")
    parser.add_argument("--shadow-rays", default="plain",
                        help="shadow-ray accelerations to run side by side (plain; riding: riding on a ray "
                             "from the light; bundles: shadow bundles; relaxed: over-relaxed steps; default plain)")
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
    parser.add_argument("--out", help="JSON results file (default: mandelbulb-bench-NNN.json here, a new name)")
    parser.add_argument("--replace", action="store_true", help="allow --out (and --plot) to overwrite a file")
    parser.add_argument("--gpu", type=int, default=0, help="EGL device index of the GPU to render on")
    add_precision_argument(parser)
    shading.add_arguments(parser)      # --ao, --exhausted, --refine-hits: override every scene's


def run(args) -> int:
    from app.measure.depth_noise import measure_depth_noise
    from app.gpu.context import headless_context

    pl = plan(args, DEFAULT_SCENES)
    ctx = headless_context(args.gpu)
    progress = Steps(pl.steps)
    bench = Bench(ctx, args.width, args.height, frames=pl.frames, warmup=args.warmup, flip_kinds=flip_kinds(args),
                  progress=progress)
    bench.precision = args.precision
    started = datetime.datetime.now(datetime.timezone.utc)
    noise = measure_depth_noise(ctx)
    result, interrupted = _measure(args, pl, ctx, bench, progress)
    if interrupted:
        sys.stderr.write(f"mandelbulb: interrupted after {progress.done} of {pl.steps} steps; "
                         f"writing what was measured\n")
    return report.finish(args, pl, ctx, result, interrupted=interrupted, done=progress.done, started=started,
                         noise=noise)


def _measure(args, pl: Plan, ctx, bench: Bench, progress: Steps) -> tuple[dict, bool]:
    """The table or the sweep, into a dict that holds what was measured when Ctrl-C or a SIGTERM
    (e.g. from `timeout`) stops it; (that dict, whether it was interrupted)."""
    previous_sigterm = signal.signal(signal.SIGTERM, _interrupt)
    interrupted, result = False, {}
    try:
        if args.sweep:
            run_sweep(bench, pl.scenes, pl.methods, pl.shadow_modes[0], pl.params, pl.alphas, pl.sweep_steps,
                      pl.iterations, out=result)
        else:
            result.update(configurations=[], references=[], skips=[])   # what a stop during the ceiling leaves
            if args.ceiling:
                precisions = sorted({choose_precision(configure(s, pl.methods[0], s.shadows, args.width, args.height,
                                                                **pl.params), args.precision) for s in pl.scenes})
                result["ceiling"] = measure_ceiling(ctx, pl.scenes[0], pl.params, sorted({m.de for m in pl.methods}),
                                                    precisions)
                progress.step("DE-throughput ceiling")
            run_table(bench, pl.scenes, pl.methods, pl.shadow_modes, pl.params, args.skips, out=result)
            add_ceiling_fractions(result)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        signal.signal(signal.SIGTERM, previous_sigterm)
        bench.release()
        progress.close()
    return result, interrupted


def _interrupt(signum, frame):
    raise KeyboardInterrupt
