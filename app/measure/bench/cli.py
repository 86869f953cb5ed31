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

Builds and looks run side by side: `--passes` and `--de` multiply the methods (the
labels gain /PASSES/DE), `--looks` the scenes (each row names its `look`; the speed-ups
and errors compare rows of one look).

Sweep mode (`--sweep`) varies alpha, max steps, iterations and the methods (the block size is part
of the method) over every given scene, prints the time-against-error table with the Pareto-optimal
settings marked, says whether the shipped defaults lie on that front, and writes a PNG plot (one
curve per method; needs matplotlib).

Output: a markdown table on stdout, every number in a JSON file (`--out`; never overwritten
unless `--replace`), a progress line on stderr.

Suites (`--suite NAME`, `--list-suites`; app/measure/bench/suites.py) are declared lists of these
measurements and of the other probes (ceiling, lockstep and DE counts, flights, posters), run under
time caps into one results folder with a manifest; `--check DIR` reads such a folder against the
targets (app/measure/bench/targets.py).
"""

from __future__ import annotations

from app.measure.bench import suite_cli
from app.measure.bench.flags import DEFAULT_SCENES, add_arguments
from app.measure.bench.plan import plan
from app.measure.bench.plan_run import measure_plan
from app.errors import UserError

__all__ = ["add_arguments", "run"]


def run(args) -> int:
    from app.gpu.context import headless_context

    if args.list_suites or args.suite is not None or args.check is not None:
        return suite_cli.run(args)
    for flag in suite_cli.SUITE_ONLY_FLAGS:
        if getattr(args, flag) is not None:
            raise UserError(f"--{flag} goes with --suite")
    pl = plan(args, DEFAULT_SCENES)
    ctx = headless_context(args.gpu)
    return 0 if measure_plan(args, pl, ctx) is None else 130
