"""A checked plan (app/measure/bench/plan.py) measured on one GL context: the table or the sweep,
stopped early by Ctrl-C, a SIGTERM or a time cap with what it measured kept, then written
(app/measure/bench/report.py)."""

from __future__ import annotations

import datetime
import sys

from app.measure.bench import report
from app.measure.bench.measure import Bench
from app.measure.bench.methods import configure
from app.measure.bench.plan import Plan, flip_kinds
from app.measure.bench.stops import TIME_CAP, run_stoppable
from app.measure.bench.sweep import run_sweep
from app.measure.bench.table import add_ceiling_fractions, measure_ceiling, run_table
from app.gpu.precision_choice import choose_precision
from app.progress import Steps


def measure_plan(args, pl: Plan, ctx, *, command: list[str] | None = None, echo: bool = True,
                 cap_s: float | None = None, extra: dict | None = None, probe=None) -> str | None:
    """Measure a checked plan on `ctx` within `cap_s` seconds (None: no cap) and write its files
    (report.finish, with `extra` keys in the JSON); returns None when every step ran, else what
    stopped it (stops.INTERRUPTED or stops.TIME_CAP: what was measured is written all the same,
    marked incomplete). `probe`: the ceiling's probe (table.measure_ceiling), e.g. a smaller one."""
    from app.measure.depth_noise import measure_depth_noise

    progress = Steps(pl.steps)
    bench = Bench(ctx, pl.width, pl.height, frames=pl.frames, warmup=args.warmup, flip_kinds=flip_kinds(args),
                  progress=progress)
    bench.precision = args.precision
    started = datetime.datetime.now(datetime.timezone.utc)
    noise = measure_depth_noise(ctx)
    result, stopped_by = _measure(args, pl, ctx, bench, progress, cap_s, probe)
    if stopped_by is not None:
        sys.stderr.write(f"mandelbulb: {'stopped at the time cap' if stopped_by == TIME_CAP else 'interrupted'} "
                         f"after {progress.done} of {pl.steps} steps; writing what was measured\n")
    report.finish(args, pl, ctx, result, stopped_by=stopped_by, done=progress.done, started=started, noise=noise,
                  command=command, echo=echo, extra=extra)
    return stopped_by


def _measure(args, pl: Plan, ctx, bench: Bench, progress: Steps, cap_s: float | None = None,
             probe=None) -> tuple[dict, str | None]:
    """The table or the sweep, into a dict that holds what was measured when Ctrl-C, a SIGTERM (e.g.
    from `timeout`) or the time cap stops it; (that dict, what stopped it or None)."""
    result = {}

    def measure():
        try:
            if args.sweep:
                run_sweep(bench, pl.scenes, pl.methods, pl.shadow_modes[0], pl.params, pl.alphas, pl.sweep_steps,
                          pl.iterations, out=result)
                return
            result.update(configurations=[], references=[], skips=[])   # what a stop during the ceiling leaves
            if args.ceiling:
                precisions = sorted({choose_precision(configure(s, pl.methods[0], s.shadows, pl.width, pl.height,
                                                                **pl.params), args.precision) for s in pl.scenes})
                result["ceiling"] = measure_ceiling(ctx, pl.scenes[0], pl.params, sorted({m.de for m in pl.methods}),
                                                    precisions, probe=probe)
                progress.step("DE-throughput ceiling")
            run_table(bench, pl.scenes, pl.methods, pl.shadow_modes, pl.params, args.skips, out=result)
        finally:
            if not args.sweep:
                add_ceiling_fractions(result)
            bench.release()
            progress.close()
    return result, run_stoppable(measure, cap_s)
