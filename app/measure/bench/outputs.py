"""The commands that write files, timed as a user runs them: `mandelbulb animate` of a flight to PNG
frames and to a video, `mandelbulb render` of a still or a poster, `mandelbulb mesh` of a grid.

animate runs in this process (its time is the command's from its call to its return: the GL
context, the compiles, every frame rendered, read back and written, and for a video the encoding;
not Python's start); its refusal (an error) is recorded in its row. render runs as a child
process, so that its peak resident memory is its own (sampled over it and its worker processes,
app/measure/process_memory.py; os.wait4's ru_maxrss, kept as max_rss_mib, is no measure of the child
alone: Linux carries the spawning process's peak over into it at exec), and its time is the child's
wall time, Python's start included; so does mesh. The files
go to a temporary folder that is removed afterwards. A stop (a cap, Ctrl-C) ends the command with
SIGTERM, which both commands handle by keeping nothing partial, and records what it had done.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import signal
import statistics
import subprocess
import shutil
import sys
import tempfile
import time
from pathlib import Path

import app
from app.measure.bench.markdown import fnum
from app.measure.process_memory import INTERVAL_S as MEMORY_INTERVAL_S, PeakTreeMemory
from app.errors import UserError
from app.model.params import ParameterError
from app.progress import Steps

#: the package's checkout: `python -m app` run here is this package, and bench/flight.json is here
SOURCE_ROOT = Path(app.__file__).resolve().parent.parent

#: the flight that animate renders: the README's example path (3 s from the front view inwards)
FLIGHT_PATH = SOURCE_ROOT / "bench" / "flight.json"

#: the video container animate writes in the measurement
VIDEO_SUFFIX = ".mp4"


def flight_duration(path: Path = FLIGHT_PATH) -> float:
    """Seconds from the path's first keyframe to its last (its keyframes' own times)."""
    from app.output.path import load_path

    keys = load_path(path).keyframes
    return keys[-1].time - keys[0].time


#: the longer flight: the same path with this many times the frames (steady state, the start-up spread thin)
LONG_FLIGHT = 4
#: frames of the flight that the stage probe renders, reads back and encodes on their own
STAGE_FRAMES = 24


def flight_argv(target: Path, fps: float, width: int, height: int) -> list[str]:
    return ["animate", str(FLIGHT_PATH), "--out", str(target), "--fps", repr(fps), "--keyframe-timing",
            "--width", str(width), "--height", str(height)]


def measure_animate(ctx, m, out: dict) -> None:
    """Measurement `m` (app/measure/bench/suites.py): FLIGHT_PATH at m.size. First its stages on their
    own (`stages`, measure_stages: render, read-back, PNG encode on one core and by the writer pool,
    video encode). Then the whole command, end to end, for a short flight of about m.frames frames
    (--fps m.frames / its duration, keyframe timing) and a long one of LONG_FLIGHT times as many, each
    to PNG frames and to a video (where PyAV is installed); per run the frames written, the command's
    seconds and frames per second. Fills `out` as it goes (a stop keeps what was measured)."""
    if not FLIGHT_PATH.exists():
        out.update(rows=[], missing=f"{FLIGHT_PATH} (the flight path of a source checkout)")
        return
    fps = m.frames / flight_duration()
    width, height = m.size
    rows = []
    out.update(path=str(FLIGHT_PATH.relative_to(SOURCE_ROOT)), width=width, height=height, fps=fps,
               long_fps=LONG_FLIGHT * fps, rows=rows)
    outputs = ["png"]
    try:
        import av  # noqa: F401
        outputs.append("video")
    except ImportError:
        out["video_skipped"] = "PyAV is not installed (pip install -e '.[video]')"
    runs = [(flight, output) for flight in ("short", "long") for output in outputs]
    progress = Steps(1 + len(runs), m.name)
    try:
        with tempfile.TemporaryDirectory(prefix="mandelbulb-bench-") as tmp:
            out["stages"] = stages = {}
            measure_stages(ctx, flight_argv(Path(tmp) / "unused", fps, width, height), Path(tmp), stages,
                           video="video" in outputs)
            progress.step(f"stages: render {fnum(stages.get('render_ms'), '.2f')} ms, encode "
                          f"{fnum(stages.get('png_encode_ms'), '.1f')} ms a core")
            for flight, output in runs:
                target = Path(tmp) / flight / ("frames" if output == "png" else f"flight{VIDEO_SUFFIX}")
                target.parent.mkdir(exist_ok=True)
                frames_dir = target if output == "png" else target.with_name(target.name + ".frames")
                argv = flight_argv(target, fps * (LONG_FLIGHT if flight == "long" else 1), width, height)
                shown = [a if a != str(target) else target.name for a in argv]
                row = {"flight": flight, "output": output,
                       "command": "mandelbulb " + " ".join(shown).replace(str(FLIGHT_PATH), out["path"])}
                rows.append(row)
                started = time.perf_counter()
                try:
                    with contextlib.redirect_stdout(io.StringIO()) as said:
                        row["rc"] = animate(argv[1:])
                except (UserError, ParameterError) as e:
                    row.update(rc=2, error=str(e))
                finally:
                    row["seconds"] = time.perf_counter() - started
                    row["frames"] = (len(list(frames_dir.glob("frame-*.png"))) if output == "png" else
                                     _video_frames(target) if target.exists() else 0)
                    row["fps"] = row["frames"] / row["seconds"] if row["seconds"] > 0 else None
                row["report"] = (said.getvalue().strip().splitlines() or [None])[-1]
                shutil.rmtree(target.parent)
                progress.step(f"{flight} {output}: {row['frames']} frames, {fnum(row['fps'], '.1f')} fps")
    finally:
        progress.close()


def _median(values: list[float]) -> float | None:
    return float(statistics.median(values)) if values else None


def measure_stages(ctx, argv: list[str], tmp: Path, out: dict, video: bool = True) -> None:
    """Each stage of a flight's frame on its own, on STAGE_FRAMES frames spread over the flight of
    animate's `argv` (its scenes and size), into `out` as it goes:

        render_ms        wall ms of drawing a frame and packing its 8-bit RGB on the GPU, to the
                         GPU's finish (median; after 3 frames of warm-up)
        readback_ms      wall ms of copying a finished frame's 8-bit RGB out of its pixel buffer
        png_encode_ms    CPU ms of one core writing one frame's PNG file (this process, median)
        png_bytes        bytes of a frame's PNG (median)
        pool_fps         frames per second of the PNG writer's pool (app/output/frame_writer.py, one
                         process per CPU) writing 4 frames a worker, after one each to start
        video_encode_fps frames per second of the video's encoders (app/output/video.py) on the frames
                         held in memory, repeated to the flight's length
    """
    from app.gpu.pass_choice import resolve
    from app.gpu.readback import Readback
    from app.gpu.renderer import Renderer
    from app.output import animate as command
    from app.output.frame_writer import WORKERS, FrameWriter, write_frame_file
    from app.output.tasks import frame_attributes

    parser = argparse.ArgumentParser(prog="mandelbulb animate")
    command.add_arguments(parser)
    flight, scenes = command.scenes_from_args(parser.parse_args(argv[1:]))
    picked = [scenes[round(k * (len(scenes) - 1) / max(1, STAGE_FRAMES - 1))] for k in range(STAGE_FRAMES)]
    width, height = scenes[0].width, scenes[0].height
    out.update(frames=len(picked), workers=WORKERS)
    renderer = Renderer(ctx, width, height, passes=resolve(ctx, "auto"))
    ring = Readback(renderer, "rgb8", depth=1)
    render_ms, readback_ms, images = [], [], []
    try:
        for k, scene in enumerate(picked[:3] + picked):
            started = time.perf_counter()
            ring.render(scene, k)
            ctx.finish()
            drawn = time.perf_counter()
            ((_, pixels),) = ring.drain()
            if k >= 3:
                render_ms.append(1000 * (drawn - started))
                readback_ms.append(1000 * (time.perf_counter() - drawn))
                images.append(pixels)
    finally:
        ring.release()
        renderer.release()
    out.update(render_ms=_median(render_ms), readback_ms=_median(readback_ms))

    encode_ms, sizes = [], []
    for k, pixels in enumerate(images):
        path = tmp / f"stage-{k:03d}.png"
        started = time.process_time()
        write_frame_file(pixels, path, frame_attributes(picked[k]))
        encode_ms.append(1000 * (time.process_time() - started))
        sizes.append(path.stat().st_size)
        path.unlink()
    out.update(png_encode_ms=_median(encode_ms), png_bytes=_median(sizes))

    count, done = 5 * WORKERS, []
    writer = FrameWriter(lambda index: done.append(time.perf_counter()))
    try:
        writer.wait_started()
        for k in range(count):
            writer.submit(images[k % len(images)], tmp / f"pool-{k:04d}.png", {}, k)
    finally:
        writer.close()
    for p in tmp.glob("pool-*.png"):
        p.unlink()
    timed = done[WORKERS:]            # after the first frame of each worker
    if len(timed) > 1:
        out["pool_fps"] = (len(timed) - 1) / (timed[-1] - timed[0])

    if video:
        from app.output.video import SegmentedVideo, choose_encoder

        n = len(scenes)
        target = tmp / f"stages{VIDEO_SUFFIX}"
        encoder = choose_encoder()
        clip = SegmentedVideo(target, [f"stage frame {k}" for k in range(n)], flight.fps, (width, height), encoder)
        clip.prepare(replace=True)
        started = time.perf_counter()
        try:
            for k in clip.missing_frames():
                clip.add(k, images[k % len(images)])
        finally:
            clip.close()
        clip.join()
        out.update(video_encode_fps=n / (time.perf_counter() - started), video_encoder=encoder.codec)
        target.unlink(missing_ok=True)


def animate(argv: list[str]) -> int:
    """`mandelbulb animate ARGV` as its command runs it (its own flags and run; a stop propagates)."""
    from app.output import animate as command

    parser = argparse.ArgumentParser(prog="mandelbulb animate")
    command.add_arguments(parser)
    return command.run(parser.parse_args(argv))


def _video_frames(path: Path) -> int:
    """Frames of a finished video (0 for one that cannot be read)."""
    import av

    try:
        with av.open(str(path)) as container:
            return sum(1 for _ in container.decode(video=0))
    except (OSError, av.error.FFmpegError):
        return 0


def animate_markdown(out: dict) -> str:
    st = out.get("stages") or {}
    lines = [f"`mandelbulb animate {out.get('path')}` at {out.get('width')} x {out.get('height')}.", "",
             f"Each stage on its own, {st.get('frames', 0)} frames of the flight: render "
             f"{fnum(st.get('render_ms'), '.2f')} ms (to the GPU's finish), read-back {fnum(st.get('readback_ms'), '.2f')} "
             f"ms, PNG encode {fnum(st.get('png_encode_ms'), '.1f')} ms of one core "
             f"({fnum((st.get('png_bytes') or 0) / 1e6, '.2f')} MB), the PNG writer pool of {st.get('workers', '?')} "
             f"processes {fnum(st.get('pool_fps'), '.1f')} fps, video encode ({st.get('video_encoder', '-')}) "
             f"{fnum(st.get('video_encode_fps'), '.1f')} fps.", "",
             f"End to end (the command's time: context, compiles, render, read-back, writing"
             f"{', encoding' if any(r['output'] == 'video' for r in out.get('rows', [])) else ''}): the short flight at "
             f"{fnum(out.get('fps'), '.2f')} fps of flight, the long one at {fnum(out.get('long_fps'), '.2f')}.", "",
             "| flight | output | frames | seconds | frames per second |", "|---|---|---|---|---|"]
    lines += [f"| {r.get('flight', 'short')} | {r['output']} | {r['frames']} | {fnum(r['seconds'], '.2f')} | "
              f"{fnum(r['fps'], '.1f')} |" for r in out.get("rows", [])]
    if out.get("video_skipped"):
        lines += ["", f"No video: {out['video_skipped']}."]
    if out.get("missing"):
        lines += ["", f"Not measured: no {out['missing']}."]
    return "\n".join(lines)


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
                    row = {"scene": name, "look": look or "default", "command": "mandelbulb " + " ".join(argv)}
                    rows.append(row)
                    row.update(run_child([sys.executable, "-m", "app", *argv, "--out", str(Path(tmp) / "image.png")]))
                    for f in Path(tmp).iterdir():   # a stopped poster leaves its checkpoint folder
                        shutil.rmtree(f) if f.is_dir() else f.unlink()
                    if row["stopped"]:
                        raise KeyboardInterrupt
                    progress.step(f"{name}: {fnum(row['seconds'], '.2f')} s, {fnum(row['max_rss_mib'], '.0f')} MiB")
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
                argv = ["mesh", "--scene", name, "--resolution", str(m.resolution)]
                row = {"scene": name, "resolution": m.resolution,
                       "command": "mandelbulb " + " ".join(argv) + f" --out {name}-{m.resolution}.stl"}
                rows.append(row)
                row.update(run_child([sys.executable, "-m", "app", *argv, "--out",
                                      str(Path(tmp) / f"{name}-{m.resolution}.stl")]))
                row["mesh_seconds"] = row.pop("render_seconds")
                row.update(_mesh_counts(row["report"]))
                for f in Path(tmp).iterdir():   # a stopped export leaves its checkpoint folder
                    shutil.rmtree(f) if f.is_dir() else f.unlink()
                if row["stopped"]:
                    raise KeyboardInterrupt
                progress.step(f"{name}: {fnum(row['seconds'], '.2f')} s, {fnum(row['max_rss_mib'], '.0f')} MiB, "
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

