"""`mandelbulb animate` of a flight to PNG frames and to a video, timed as a user runs it, and each of
its stages on its own. animate runs in this process (its time is the command's from its call to its
return: the GL context, the compiles, every frame rendered, read back and written, and for a video
the encoding; not Python's start); its refusal (an error) is recorded in its row. The commands that
run as child processes (render, mesh) are app/measure/bench/child_commands.py's.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import shutil
import tempfile
import time
from pathlib import Path

import app
from app.measure.bench.markdown import fnum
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
