"""`mandelbulb render` of a still or a poster and `mandelbulb mesh` of a grid, timed as a user runs them:
each as a child process, so that its peak resident memory is its own (sampled over it and its worker
processes, app/measure/process_memory.py; os.wait4's ru_maxrss, kept as max_rss_mib, is no measure of
the child alone: Linux carries the spawning process's peak over into it at exec), and its time is the
child's wall time, Python's start included. The files go to a temporary folder that is removed
afterwards. A stop (a cap, Ctrl-C) ends the command with SIGTERM, which both commands handle by
keeping nothing partial, and records what it had done.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from app.measure.bench.markdown import fnum
from app.measure.bench.outputs import SOURCE_ROOT
from app.measure.process_memory import INTERVAL_S as MEMORY_INTERVAL_S, PeakTreeMemory
from app.progress import Steps


def run_command(row: dict, argv: list[str], tmp: Path, out_name: str) -> dict:
    """`mandelbulb ARGV --out TMP/OUT_NAME` as a child process (run_child), its results into `row`
    (whose "command" it sets); then TMP emptied (a stopped command leaves its checkpoint folder there).
    The caller raises KeyboardInterrupt where row["stopped"], once it has read the row."""
    row["command"] = "mandelbulb " + " ".join(argv) + f" --out {out_name}"
    row.update(run_child([sys.executable, "-m", "app", *argv, "--out", str(tmp / out_name)]))
    for f in tmp.iterdir():
        shutil.rmtree(f) if f.is_dir() else f.unlink()
    return row


def measure_render(ctx, m, out: dict) -> None:
    """Measurement `m`: `mandelbulb render` of each of its scenes at m.size with m.samples samples
    (in each of m.looks, else render's default look) as a child process; per render its wall
    seconds, peak resident memory and report line. Fills `out["rows"]` as it goes."""
    width, height = m.size
    looks = list(m.looks) or [None]
    rows = []
    out.update(width=width, height=height, samples=m.samples, rows=rows)
    progress = Steps(len(m.scenes) * len(looks), m.name)
    try:
        with tempfile.TemporaryDirectory(prefix="mandelbulb-bench-") as tmp:
            for name in m.scenes:
                for look in looks:
                    argv = ["render", "--scene", name, "--width", str(width), "--height", str(height),
                            "--samples", str(m.samples), *(["--look", look] if look else [])]
                    row = {"scene": name, "look": look or "default"}
                    rows.append(row)
                    if run_command(row, argv, Path(tmp), "image.png")["stopped"]:
                        raise KeyboardInterrupt
                    progress.step(f"{name}: {fnum(row['seconds'], '.2f')} s, {fnum(peak_memory_mib(row), '.0f')} MiB")
    finally:
        progress.close()


#: seconds a stopped child has to finish its SIGTERM handling before it is killed
CHILD_GRACE_S = 10.0


def run_child(argv: list[str]) -> dict:
    """Run argv in SOURCE_ROOT; its wall seconds, exit code, peak resident memory (MiB: tree_rss_mib of
    it and its descendants together, app/measure/process_memory.py; max_rss_mib, os.wait4's, which
    is at least this process's own peak when it spawned the child),
    the last line of its stdout and stderr, and whether a stop (cap, Ctrl-C: a KeyboardInterrupt here)
    ended it early (SIGTERM, then SIGKILL after CHILD_GRACE_S)."""
    with tempfile.TemporaryFile("w+") as stdout, tempfile.TemporaryFile("w+") as stderr:
        started = time.perf_counter()
        proc = subprocess.Popen(argv, cwd=SOURCE_ROOT, stdout=stdout, stderr=stderr)
        stopped = False
        with PeakTreeMemory(proc.pid) as memory:
            try:
                _, status, usage = os.wait4(proc.pid, 0)
            except KeyboardInterrupt:
                stopped = True
                proc.send_signal(signal.SIGTERM)
                status, usage = _reap(proc)
        proc.returncode = os.waitstatus_to_exitcode(status)    # reaped here, not by Popen
        seconds = time.perf_counter() - started
        stdout.seek(0)
        stderr.seek(0)
        said, errors = stdout.read().strip().splitlines(), stderr.read().strip().splitlines()
    report = next((line for line in reversed(said) if line.startswith(("wrote", "replaced"))), None)
    tree = memory.peak_bytes
    return {"rc": proc.returncode, "seconds": seconds, "max_rss_mib": usage.ru_maxrss / 1024.0,
            "tree_rss_mib": tree / 2 ** 20 if tree else None,
            "report": report, "render_seconds": _reported_seconds(report), "stopped": stopped,
            "error": errors[-1] if proc.returncode not in (0, None) and errors and not stopped else None}


def _reap(proc) -> tuple[int, object]:
    deadline = time.monotonic() + CHILD_GRACE_S
    while time.monotonic() < deadline:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            return status, usage
        time.sleep(0.05)
    proc.kill()
    _, status, usage = os.wait4(proc.pid, 0)
    return status, usage


_SECONDS = re.compile(r"[,;] ([0-9.]+) s on ")


def _reported_seconds(report: str | None) -> float | None:
    """The seconds a render's or a mesh's report line gives for its own work (from its context on, without
    Python's start), or None."""
    match = _SECONDS.search(report or "")
    return float(match.group(1)) if match else None


def peak_memory_mib(row: dict) -> float | None:
    """A command's peak resident memory: sampled over all its processes where it was, else os.wait4's
    (the rows of results made before the sampling)."""
    return row.get("tree_rss_mib") or row.get("max_rss_mib")


def render_markdown(out: dict) -> str:
    lines = [f"`mandelbulb render` at {out.get('width')} x {out.get('height')} with {out.get('samples')} samples "
             f"(a child process: its wall time, Python's start included, and its peak resident memory, "
             f"sampled every {1000 * MEMORY_INTERVAL_S:.0f} ms)", "",
             "| scene | look | seconds | render's own seconds | peak memory MiB | exit |", "|---|---|---|---|---|---|"]
    lines += [f"| {r['scene']} | {r['look']} | {fnum(r.get('seconds'), '.2f')} | "
              f"{fnum(r.get('render_seconds'), '.2f', '-')} | "
              f"{fnum(peak_memory_mib(r), '.0f', '-')} | {'stopped' if r.get('stopped') else r.get('rc')} |"
              for r in out.get("rows", [])]
    return "\n".join(lines)


def measure_mesh(ctx, m, out: dict) -> None:
    """Measurement `m`: `mandelbulb mesh` of each of its scenes at m.resolution to an STL file as a child
    process; per export its wall seconds, peak resident memory, triangles and whether the report says
    watertight. Fills `out["rows"]` as it goes."""
    rows = []
    out.update(resolution=m.resolution, rows=rows)
    progress = Steps(len(m.scenes), m.name)
    try:
        with tempfile.TemporaryDirectory(prefix="mandelbulb-bench-") as tmp:
            for name in m.scenes:
                row = {"scene": name, "resolution": m.resolution}
                rows.append(row)
                run_command(row, ["mesh", "--scene", name, "--resolution", str(m.resolution)], Path(tmp),
                            f"{name}-{m.resolution}.stl")
                row["mesh_seconds"] = row.pop("render_seconds")
                row.update(_mesh_counts(row["report"]))
                if row["stopped"]:
                    raise KeyboardInterrupt
                progress.step(f"{name}: {fnum(row['seconds'], '.2f')} s, {fnum(peak_memory_mib(row), '.0f')} MiB, "
                              f"{row.get('triangles')} triangles")
    finally:
        progress.close()


_MESH_COUNTS = re.compile(r"\((\d+) vertices, (\d+) triangles, (watertight|not watertight)")


def _mesh_counts(report: str | None) -> dict:
    """Vertices, triangles and watertightness from a mesh's report line (none where it has none)."""
    match = _MESH_COUNTS.search(report or "")
    if not match:
        return {"vertices": None, "triangles": None, "watertight": None}
    return {"vertices": int(match.group(1)), "triangles": int(match.group(2)),
            "watertight": match.group(3) == "watertight"}


WATERTIGHT = {True: "yes", False: "no", None: "-"}


def mesh_markdown(out: dict) -> str:
    lines = [f"`mandelbulb mesh` at {out.get('resolution')}^3 to STL (a child process: its wall time, Python's "
             "start included; peak resident memory of it and its worker processes together, sampled every "
             f"{1000 * MEMORY_INTERVAL_S:.0f} ms)", "",
             "| scene | resolution | triangles | watertight | seconds | mesh's own seconds | peak memory MiB | exit |",
             "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r['scene']} | {r['resolution']} | {fnum(r.get('triangles'), ',d', '-')} | "
              f"{WATERTIGHT[r.get('watertight')]} | {fnum(r.get('seconds'), '.2f')} | "
              f"{fnum(r.get('mesh_seconds'), '.2f', '-')} | {fnum(peak_memory_mib(r), '.0f', '-')} | "
              f"{'stopped' if r.get('stopped') else r.get('rc')} |" for r in out.get("rows", [])]
    return "\n".join(lines)

