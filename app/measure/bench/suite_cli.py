"""`mandelbulb bench --list-suites`, `--suite NAME [--out DIR] [--pack FILE.tgz]` and `--check DIR`.

A suite run checks everything it can before measuring (the suite's name, the folder and the
archive are new, every measurement plans), writes the results folder (app/measure/bench/
results_folder.py), prints the targets against it (app/measure/bench/targets.py) and exits 0, or
130 when interrupted (what was measured is written, the manifest says what was not).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import shlex
import shutil
from pathlib import Path

from app.measure.bench import results_folder, targets
from app.measure.bench.flags import add_arguments
from app.measure.bench.suite_run import plan_suite, run_suite
from app.measure.bench.suites import SUITES, Suite, list_suites
from app.errors import UserError
from app.output.mesh import RESOLUTION_RANGE
from app.output.atomic import write_text

#: the bench flags that go with --suite (its others are what a suite declares for itself)
#: flags that mean something only with --suite
SUITE_ONLY_FLAGS = ("resolution", "pack", "commit", "only")
#: the flags --suite takes
SUITE_FLAGS = ("width", "height", "frames", "out", "gpu", "suite", "list_suites", "check") + SUITE_ONLY_FLAGS


def run(args) -> int:
    if args.list_suites:
        print(list_suites())
        return 0
    if args.check is not None:
        if args.suite is not None:
            raise UserError("--check reads a results folder; run the suite first, then --check its folder")
        print(targets.check(Path(args.check)))
        return 0
    return run_suite_command(args)


def run_suite_command(args) -> int:
    from app.measure import metrics
    from app.gpu.context import describe, headless_context

    suite = SUITES.get(args.suite)
    if suite is None:
        raise UserError(f"unknown suite {args.suite!r}: choose from {', '.join(SUITES)} (--list-suites)")
    _refuse_declared(args)
    if args.only is not None:
        suite = only(suite, args.only)
    if (args.width is None) != (args.height is None):
        raise UserError("a suite's size override needs both --width and --height")
    size = (args.width, args.height) if args.width is not None else None
    if size is not None and not all(1 <= v <= 16384 for v in size):
        raise UserError("--width and --height must be in [1, 16384]")
    if args.frames is not None and args.frames < 1:
        raise UserError("--frames must be at least 1")
    if args.resolution is not None:
        low, high = RESOLUTION_RANGE
        if not low <= args.resolution <= high:
            raise UserError(f"--resolution must be in [{low}, {high}]")
        if not any(m.kind == "mesh" for m in suite.measurements):
            raise UserError(f"--resolution sets a mesh export's grid; suite {suite.name} exports no mesh")
    pack_path = Path(args.pack) if args.pack is not None else None
    if pack_path is not None:
        results_folder.check_pack(pack_path)
    if args.out is not None:
        out = Path(args.out)
        if out.exists():
            raise UserError(f"{str(out)!r} exists; a suite writes a new folder: choose another --out")
    commit, dirty = results_folder.commit_of(args.commit)

    ctx = headless_context(args.gpu)
    today = datetime.datetime.now(datetime.timezone.utc)
    gpu = ctx.info.get("GL_RENDERER")
    folder = out if args.out is not None else results_folder.new_folder(
        results_folder.RESULTS_ROOT, today.date().isoformat(), results_folder.gpu_slug(gpu))
    flip = metrics.flip_available()
    plot = _matplotlib_available()
    results_folder.make_folder(folder)
    try:
        planned = plan_suite(suite, folder, size=size, frames=args.frames, resolution=args.resolution, flip=flip,
                             plot=plot)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)      # nothing measured: leave no empty folder
        raise
    manifest = {"suite": suite.name, "date": today.date().isoformat(), "commit": commit, "gpu": gpu,
                "driver": ctx.info.get("GL_VERSION"), "command": _command(args, folder, pack_path),
                "files": {}, "device": describe(ctx), "started_utc": today.isoformat(timespec="seconds"),
                "what": suite.what, "overrides": {"size": list(size) if size else None, "frames": args.frames,
                              "resolution": args.resolution},
                **({"commit_dirty": dirty} if dirty is not None else {}),
                **({} if flip else {"without": ["FLIP (pip install flip-evaluator)"]}),
                **({} if plot else {"without_plot": "matplotlib is not installed"})}
    finished = run_suite(ctx, suite, planned, folder, manifest, pack_path)
    check = targets.check(folder)
    write_text(folder / targets.CHECK_FILE, check + "\n")
    manifest["files"][targets.CHECK_FILE] = "the targets against this folder (mandelbulb bench --check)"
    results_folder.save(folder, manifest, pack_path)
    print(check)
    print(f"\nwrote {folder}" + (f" and {pack_path}" if pack_path is not None else "")
          + ("" if manifest.get("complete") else " (incomplete: see its manifest)"))
    return 0 if finished else 130


def only(suite: Suite, names: str) -> Suite:
    """The suite with only the measurements `names` (comma-separated) names, in its own order."""
    wanted = [n.strip() for n in names.split(",") if n.strip()]
    known = [m.name for m in suite.measurements]
    unknown = [n for n in wanted if n not in known]
    if not wanted or unknown:
        raise UserError(f"--only: suite {suite.name} has no measurement {', '.join(unknown) or repr(names)} "
                        f"(it has {', '.join(known)})")
    return dataclasses.replace(suite, measurements=tuple(m for m in suite.measurements if m.name in wanted))


def _refuse_declared(args) -> None:
    """A flag that a suite's measurements declare themselves (scenes, methods, parameters ...) is
    an error beside --suite rather than silently ignored."""
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    for action in parser._actions:
        if action.dest in SUITE_FLAGS or action.dest == "help":
            continue
        if getattr(args, action.dest, action.default) != action.default:
            raise UserError(f"--suite declares its own measurements: {action.option_strings[0]} does not go with "
                            f"it (a suite takes --width and --height, --frames, --resolution, --only, --out, --pack, "
                            f"--commit, --gpu)")


def _matplotlib_available() -> bool:
    try:
        import matplotlib  # noqa: F401
        return True
    except ImportError:
        return False


def _command(args, folder: Path, pack_path: Path | None) -> str:
    """The command line of this run, as a user would type it again."""
    argv = ["mandelbulb", "bench", "--suite", args.suite, "--out", str(folder)]
    if pack_path is not None:
        argv += ["--pack", str(pack_path)]
    if args.width is not None:
        argv += ["--width", str(args.width), "--height", str(args.height)]
    if args.frames is not None:
        argv += ["--frames", str(args.frames)]
    if args.resolution is not None:
        argv += ["--resolution", str(args.resolution)]
    if args.only is not None:
        argv += ["--only", args.only]
    if args.gpu:
        argv += ["--gpu", str(args.gpu)]
    return shlex.join(argv)
