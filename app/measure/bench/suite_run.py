"""One suite run: every measurement checked first, then each run under its time cap into the results
folder, the manifest rewritten and the archive repacked after each, so that whatever stops the run
(a cap, Ctrl-C, a SIGTERM, the machine taken back) leaves a folder that says what it holds.

A table or sweep measurement is planned and measured by the bench's own machinery (plan,
measure_plan); the other kinds are a function that fills a dict as it measures and one that writes
its tables (KINDS). A cap stops one measurement, which is written marked incomplete ("complete":
false, "stopped_by": "time cap"), and the suite goes on; an interrupt writes the same and ends the
suite, the measurements not run marked so in the manifest. A measurement that fails (an error, not
a stop) is marked failed with its traceback in the manifest, and the suite goes on.
"""

from __future__ import annotations

import argparse
import datetime
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from app.measure.bench import antialias, child_commands, counts, flight, lockstep, outputs, probes, shadow_reuse
from app.measure.bench.flags import DEFAULT_SCENES, add_arguments
from app.measure.bench.plan import plan
from app.measure.bench.plan_run import measure_plan
from app.measure.bench.results_folder import save
from app.measure.bench.stops import INTERRUPTED, run_stoppable, stops
from app.measure.bench.suites import Measurement, Suite
from app.measure.results import gpu_info, write_json
from app.output.atomic import write_text

#: kind -> (measure(ctx, measurement, out dict), markdown(out dict) -> str)
KINDS = {
    "ceiling": (probes.measure_probe, probes.probe_markdown),
    "de_accuracy": (probes.measure_accuracy, probes.accuracy_markdown),
    "lockstep": (lockstep.measure_lockstep, lockstep.lockstep_markdown),
    "counts": (counts.measure_counts, counts.counts_markdown),
    "flight": (flight.measure_flight, flight.flight_markdown),
    "animate": (outputs.measure_animate, outputs.animate_markdown),
    "render": (child_commands.measure_render, child_commands.render_markdown),
    "mesh": (child_commands.measure_mesh, child_commands.mesh_markdown),
    "antialias": (antialias.measure_antialias, antialias.antialias_markdown),
    "shadow_reuse": (shadow_reuse.measure_shadow_reuse, shadow_reuse.shadow_reuse_markdown),
}
BENCH_KINDS = ("table", "sweep")

#: a measurement left less than this by the suite's budget is not started
MIN_CAP_S = 5.0


@dataclass
class Planned:
    """A measurement ready to run: for a bench kind its parsed arguments and checked plan."""
    measurement: Measurement
    args: argparse.Namespace | None = None
    plan: object = None
    probe: object = None     # a smoke run's smaller ceiling probe (probes.sized_probe)

    @property
    def name(self) -> str:
        return self.measurement.name


def plan_suite(suite: Suite, folder: Path, *, size=None, frames=None, resolution=None, flip: bool = True,
               plot: bool = True) -> list[Planned]:
    """Every measurement with the overrides, a bench kind's flags parsed and planned exactly as the
    command line would be (so a declaration that bench refuses fails here, before anything runs);
    with a size override a table's ceiling probe has width x height invocations, as a ceiling
    measurement's has.
    flip / plot False: FLIP or matplotlib is missing, and the tables go without FLIP or the plot."""
    planned = []
    for m in suite.measurements:
        m = m.with_overrides(size, frames, resolution)
        if m.kind in BENCH_KINDS:
            parser = argparse.ArgumentParser(prog=f"mandelbulb bench ({m.name})")
            add_arguments(parser)
            argv = m.bench_argv() + ([] if flip else ["--no-flip"]) + ([] if plot else ["--no-plot"])
            if m.kind == "sweep" and not flip:
                argv += ["--error", "depth_p99"]
            args = parser.parse_args(argv + ["--out", str(folder / f"{m.name}.json")])
            args.argv = argv
            pl = plan(args, DEFAULT_SCENES)
            pl.markdown = folder / f"{m.name}.md"
            planned.append(Planned(m, args, pl, probes.sized_probe(*size, repeats=m.frames) if size else None))
        elif m.kind in KINDS:
            planned.append(Planned(m))
        else:
            raise ValueError(f"measurement {m.name}: no kind {m.kind!r}")
    return planned


def run_suite(ctx, suite: Suite, planned: list[Planned], folder: Path, manifest: dict,
              pack_path: Path | None = None) -> bool:
    """Run the planned measurements into `folder`, with `manifest` (suite, date, commit, GPU, command
    ...) written there before the first and after each; True when it was not interrupted."""
    records = manifest.setdefault("measurements", [])
    records[:] = [{"name": p.name, "kind": p.measurement.kind, "what": p.measurement.what,
                   "cap_s": p.measurement.cap_s, "status": "not run"} for p in planned]
    manifest.update(complete=False, files={})
    started = time.monotonic()
    save(folder, manifest, pack_path)
    interrupted = False
    with stops():               # a stop between measurements ends the suite as one inside them does
        try:
            for k, (p, record) in enumerate(zip(planned, records)):
                cap = p.measurement.cap_s
                if suite.budget_s is not None:
                    cap = min(cap, suite.budget_s - (time.monotonic() - started))
                    if cap < MIN_CAP_S:
                        record["status"] = f"not run: the suite's {suite.budget_s:g} s were spent"
                        continue
                sys.stderr.write(f"suite {suite.name} [{k + 1}/{len(planned)}] {p.name} (cap {cap:.0f} s)\n")
                t0 = time.monotonic()
                failure = None
                try:
                    stopped_by = (_run_bench(ctx, p, cap) if p.measurement.kind in BENCH_KINDS else
                                  _run_kind(ctx, p.measurement, folder, cap))
                except Exception as e:     # one measurement's failure is for the manifest to say; the rest runs
                    stopped_by, failure = None, f"{type(e).__name__}: {e}"
                    record["traceback"] = traceback.format_exc()
                record.update(cap_s=round(cap, 1), seconds=round(time.monotonic() - t0, 2),
                              complete=stopped_by is None and failure is None, stopped_by=stopped_by,
                              status=(f"failed: {failure}" if failure else
                                      "complete" if stopped_by is None else f"stopped: {stopped_by}"))
                if p.args is not None:
                    record["command"] = "mandelbulb bench " + " ".join(p.args.argv)
                _add_files(manifest, folder, p.measurement)
                sys.stderr.write(f"suite {suite.name}: {p.name} {record['status']} after {record['seconds']:.1f} s\n")
                save(folder, manifest, pack_path)
                if stopped_by == INTERRUPTED:
                    raise KeyboardInterrupt
        except KeyboardInterrupt:
            interrupted = True
            for record in records:
                if record["status"] == "not run":
                    record["status"] = "not run: the suite was interrupted"
    manifest["complete"] = not interrupted and all(r.get("complete") for r in records)
    manifest["seconds"] = round(time.monotonic() - started, 1)
    save(folder, manifest, pack_path)
    return not interrupted


def _add_files(manifest: dict, folder: Path, m: Measurement) -> None:
    """The measurement's files in the manifest's list, each with what it holds."""
    for suffix, what in ((".json", m.what), (".md", f"the tables of {m.name}.json"),
                         (".png", f"the plot of {m.name}.json")):
        if (folder / f"{m.name}{suffix}").exists():
            manifest["files"][f"{m.name}{suffix}"] = what


def _run_bench(ctx, p: Planned, cap: float) -> str | None:
    return measure_plan(p.args, p.plan, ctx, command=["mandelbulb", "bench", *p.args.argv], echo=False, cap_s=cap,
                        extra={"measurement": p.name, "what": p.measurement.what, "cap_s": round(cap, 1)},
                        probe=p.probe)


def _run_kind(ctx, m: Measurement, folder: Path, cap: float) -> str | None:
    """A probe's measurement: its dict filled under the cap, then written with what stopped it."""
    from app.gpu.context import describe

    measure, markdown = KINDS[m.kind]
    out = {"mandelbulb_bench": 1, "mode": m.kind, "measurement": m.name, "what": m.what, "gpu": gpu_info(ctx),
           "driver": ctx.info.get("GL_VERSION"), "device": describe(ctx),
           "started_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
           "cap_s": round(cap, 1)}
    stopped_by = run_stoppable(lambda: measure(ctx, m, out), cap)
    out.update(complete=stopped_by is None, stopped_by=stopped_by)
    write_json(out, folder / f"{m.name}.json")
    note = f"\n\n**Incomplete**: {stopped_by} after {cap:.0f} s." if stopped_by == "time cap" else \
        ("\n\n**Incomplete**: interrupted." if stopped_by else "")
    write_text(folder / f"{m.name}.md", f"## {m.name}\n\n{m.what}.\n\n{markdown(out)}{note}\n")
    return stopped_by
