"""`mandelbulb animate PATH.json`: render a camera path (app/output/path.py) headless, frame by frame.

Frames go to a folder as `frame-NNNNN.png` (or `.exr`), each written atomically by app/output/images.py, or
into a video (`--out FILE.mp4`: the frames are rendered into `FILE.mp4.frames/` first, then encoded
with PyAV, the optional extra `video`). A frame that is on disk is finished, so an interrupted run
(Ctrl-C, SIGTERM, a crash) resumes where it stopped; the folder's `animation.json` holds a digest of
every frame's scene, and frames of another animation are never mixed in or replaced without
`--replace`. `--ray [ADDRESS]` spreads the frames over a Ray cluster (app/output/distributed.py).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import hashlib
import json
import re
import signal
import sys
import time
from pathlib import Path

from app.output.atomic import write_text
from app.output.tasks import frame_attributes, render_frame  # noqa: F401 (importable here)
from app.output.video import VIDEO_SUFFIXES, encode_video
from app import flags
from app.errors import UserError
from app.gpu.antialias import render_image
from app.gpu.precision_choice import add_precision_argument, choose_precision
from app.model import shading
from app.model.look import add_look_arguments, look_from_args
from app.model.params import METHODS, PARAMETERS, RenderParams, Scene

FRAME_FORMATS = ("png", "exr")
MANIFEST = "animation.json"
_FRAME_NAME = re.compile(r"^frame-\d+\.(png|exr)$")


def frame_name(index: int, count: int, fmt: str) -> str:
    return f"frame-{index:0{max(5, len(str(count - 1)))}d}.{fmt}"


# -- planning -------------------------------------------------------------------------------------
def flight_from_args(args):
    """The path file with the command's overrides, as a Flight at --fps."""
    from app.output.path import Flight, load_path

    path = load_path(args.path)
    if args.width is not None:
        path.width = args.width
    if args.height is not None:
        path.height = args.height
    if args.method is not None:
        path.method = args.method
    if args.shadows is not None:
        path.shadows = args.shadows
    Scene(width=path.width, height=path.height)   # validates the size with the scene's message
    overrides = {spec.name: spec.check(getattr(args, spec.name)) for spec in PARAMETERS.values()
                 if getattr(args, spec.name, None) is not None}
    if overrides:
        for k in path.keyframes:
            k.params = RenderParams(**{**dataclasses.asdict(k.params), **overrides})
    return Flight(path, args.fps, timing="keyframes" if args.keyframe_timing else None, speed=args.speed)


def digest(scenes: list[Scene]) -> str:
    h = hashlib.sha256()
    for s in scenes:
        h.update(s.to_json().encode())
    return h.hexdigest()


def prepare_folder(folder: Path, scenes: list[Scene], fps: float, replace: bool) -> int:
    """Make `folder` hold this animation's frames: create it, or check that what is there belongs to the
    same frames (animation.json), or with `replace` remove the frames there. Returns frames removed."""
    manifest = {"mandelbulb_animation": 1, "frames": len(scenes), "fps": fps, "width": scenes[0].width,
                "height": scenes[0].height, "scenes_sha256": digest(scenes)}
    if folder.exists() and not folder.is_dir():
        raise UserError(f"--out {str(folder)!r} is a file, not a folder (a video needs a .mp4, .mkv or "
                            f".mov name)")
    parent = folder.parent if str(folder.parent) else Path(".")
    if not parent.is_dir():
        raise UserError(f"cannot write to {str(folder)!r}: folder {str(parent)!r} does not exist")
    folder.mkdir(exist_ok=True)
    frames = [p for p in folder.iterdir() if _FRAME_NAME.match(p.name)]
    for stale in folder.glob(".frame-*"):   # temporaries of a killed writer (never a finished frame)
        stale.unlink(missing_ok=True)
    removed = 0
    if replace:
        for p in frames:
            p.unlink()
        removed = len(frames)
    elif frames:
        try:
            old = json.loads((folder / MANIFEST).read_text())
        except (OSError, ValueError):
            old = None
        if not isinstance(old, dict) or old.get("scenes_sha256") != manifest["scenes_sha256"]:
            raise UserError(f"{str(folder)!r} holds frames of another animation (its {MANIFEST} "
                                f"{'differs' if old is not None else 'is missing'}); use --replace to render "
                                f"them again, or another --out")
    write_text(folder / MANIFEST, json.dumps(manifest, indent=2) + "\n", prefix=".animation.")
    return removed


# -- rendering ------------------------------------------------------------------------------------
def render_local(jobs: list[tuple[int, Scene, Path]], gpu: int, progress, passes: str = "auto",
                 precisions: list[str] | None = None) -> int:
    """Render the jobs in this process, in order; progress(index) after each. Returns frames rendered.
    `precisions`: each frame's precision by index ("float" or "double"; default float)."""
    from app.gpu.context import headless_context
    from app.gpu.pass_choice import resolve
    from app.gpu.renderer import Renderer

    from app.output.frame_writer import FrameWriter

    ctx = headless_context(gpu)
    renderer = None
    rendered = 0
    writer = FrameWriter(progress)       # frames are encoded by threads while the next ones render
    finished = False
    try:
        for index, scene, out in jobs:
            if out.exists():             # a finished frame of an earlier run: kept
                progress(index)
                continue
            if renderer is None:
                renderer = Renderer(ctx, scene.width, scene.height, passes=resolve(ctx, passes))
            renderer.precision = precisions[index] if precisions else "float"
            writer.submit(render_image(renderer, scene), out, frame_attributes(scene), index)
            rendered += 1
        finished = True
    finally:
        writer.close(cancel=not finished)
        if renderer is not None:
            renderer.release()
        ctx.release()
    return rendered


def _interrupt(signum, frame):
    raise KeyboardInterrupt


# -- command --------------------------------------------------------------------------------------
def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("path", help="camera path file (.json): keyframes, see docs/guide/files.md")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second of the flight (default 30)")
    p.add_argument("--out", required=True,
                   help="folder for frame-NNNNN.png (or .exr), or a video file .mp4/.mkv/.mov (needs PyAV)")
    p.add_argument("--format", choices=FRAME_FORMATS, default="png",
                   help="frame files in a folder: png (RGB) or exr (R, G, B, A, Z, steps); default png")
    p.add_argument("--replace", action="store_true",
                   help="render every frame again (frames on disk are kept and skipped otherwise)")
    p.add_argument("--keep-frames", action="store_true", help="video: keep the PNG frames after encoding")
    p.add_argument("--keyframe-timing", action="store_true",
                   help="use the keyframes' own times instead of timing by scale (Eq. 5.3 along the path)")
    p.add_argument("--speed", type=float, help="timing by scale: Eq. 5.3's translationSpeed, fractions of the DE "
                                               "at the camera per second (default: the path's, else 1)")
    p.add_argument("--width", type=int, help="frame width in pixels (default: the path's)")
    p.add_argument("--height", type=int, help="frame height in pixels (default: the path's)")
    p.add_argument("--method", choices=METHODS, help="override the path's method")
    p.add_argument("--shadows", action=argparse.BooleanOptionalAction, default=None, help="hard shadow of light 1")
    for spec in PARAMETERS.values():
        p.add_argument("--" + spec.name.replace("_", "-"), dest=spec.name, metavar=spec.kind.__name__.upper(),
                       help=f"override every keyframe's {spec.name} [{spec.low}..{spec.high}]")
    p.add_argument("--gpu", type=int, default=0, help="EGL device index (single process)")
    p.add_argument("--passes", choices=("auto", "fragment", "compute"), default="auto",
                   help="passes 2 and 3 as fragment or compute shaders (as for render; the same image)")
    flags.add_ray_argument(p, "frames")
    add_look_arguments(p)   # app/model/look.py: the look of every frame (default: artist, as render)
    shading.add_arguments(p)   # --ao, --exhausted, --refine-hits for every frame
    add_precision_argument(p)  # per frame: auto is double where float32 runs out


def _frames_folder(args, out: Path, video: bool) -> Path:
    """Where the frames go: --out, or beside the video; a video's needs checked before any frame."""
    if video:
        if args.format != "png":
            raise UserError("a video is encoded from PNG frames: --format exr needs --out FOLDER")
        try:
            import av  # noqa: F401  (checked before any frame is rendered)
        except ImportError:
            raise UserError("writing a video needs PyAV: pip install -e '.[video]' (or pip install av), "
                                "or give --out FOLDER for PNG frames") from None
        if out.exists() and not args.replace:
            raise UserError(f"{str(out)!r} exists; use --replace to replace it")
        return out.with_name(out.name + ".frames")
    return out


def run(args) -> int:
    out = Path(args.out)
    video = out.suffix.lower() in VIDEO_SUFFIXES
    folder = _frames_folder(args, out, video)
    if args.ray is not None:
        from app.output.distributed import require_ray
        require_ray()   # before anything is rendered or written
    if args.speed is not None and not args.speed > 0:
        raise UserError(f"--speed must be positive, got {args.speed:g}")
    flight = flight_from_args(args)
    scenes = [dataclasses.replace(s, look=look_from_args(args, s.look), **shading.overrides(args))
              for s in flight.scenes()]
    precisions = [choose_precision(s, args.precision) for s in scenes]     # --precision, frame by frame
    deep = [k for k, p in enumerate(precisions) if p == "double"]
    if args.ray is not None and deep:
        raise UserError(f"{len(deep)} frames (first: {deep[0]}) render in double precision, which runs in "
                        f"this process only: leave out --ray")
    if video and (scenes[0].width % 2 or scenes[0].height % 2):
        raise UserError(f"a video needs an even width and height (H.264 in yuv420p), got "
                            f"{scenes[0].width}x{scenes[0].height}")
    removed = prepare_folder(folder, scenes, flight.fps, args.replace)
    n = len(scenes)
    paths = [folder / frame_name(k, n, args.format) for k in range(n)]
    jobs = [(k, scenes[k], paths[k]) for k in range(n) if not paths[k].exists()]
    print(f"{n} frames ({flight.duration:.2f} s at {flight.fps:g} fps, {flight.timing} timing, keyframes at "
          f"frames {', '.join(map(str, flight.keyframe_frames))}); {n - len(jobs)} on disk kept"
          + (f", {removed} removed (--replace)" if removed else "") + f"; rendering {len(jobs)}",
          file=sys.stderr, flush=True)

    previous_sigterm = signal.signal(signal.SIGTERM, _interrupt)   # finish the frame being written
    try:
        with contextlib.ExitStack() as stack:
            if args.ray is not None and jobs:   # the cluster's start is not part of the frames' time
                from app.output.distributed import cluster
                stack.enter_context(cluster(args.ray))
            rendered, seconds = _render(args, jobs, n, precisions)
    finally:
        signal.signal(signal.SIGTERM, previous_sigterm)
    missing = [p for p in paths if not p.exists()]
    if missing:
        raise UserError(f"{len(missing)} frames were not written (first: {missing[0]})")
    print(f"rendered {rendered} frames in {seconds:.2f} s"
          + (f" ({rendered / seconds:.2f} fps)" if rendered and seconds > 0 else "") + f" into {folder}",
          flush=True)
    if video:
        _encode(args, paths, out, folder, flight)
    return 0


def _encode(args, paths: list[Path], out: Path, folder: Path, flight) -> None:
    """The frames into the video; the frames' folder removed unless --keep-frames."""
    from app.progress import bar as progress_bar

    n = len(paths)
    with progress_bar(n, "encode", "frame") as bar:
        encode_video(paths, out, flight.fps, lambda _i: bar.update())
    if not args.keep_frames:
        for p in paths:
            p.unlink()
        (folder / MANIFEST).unlink(missing_ok=True)
        try:
            folder.rmdir()
        except OSError:   # something else is in there: leave it
            pass
    print(f"wrote {out} ({n} frames, {flight.duration:.2f} s)", flush=True)


def _render(args, jobs, total: int, precisions: list[str]) -> tuple[int, float]:
    """Render the jobs (in this process or over Ray) under one progress bar of all `total` frames,
    each frame in its precision; returns (frames rendered, seconds)."""
    from app.progress import bar as progress_bar

    started = time.perf_counter()
    with progress_bar(total, "animate", "frame", initial=total - len(jobs)) as bar:
        if args.ray is not None and jobs:
            from app.output.distributed import render_frames
            rendered = render_frames(jobs, args.ray, gpu=args.gpu, gpus_per_task=args.gpus_per_task,
                                     passes=args.passes, progress=lambda _result: bar.update())
        else:
            rendered = render_local(jobs, args.gpu, lambda _index: bar.update(), args.passes, precisions)
    return rendered, time.perf_counter() - started
