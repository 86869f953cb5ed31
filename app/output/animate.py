"""`mandelbulb animate PATH.json`: render a camera path (app/output/path.py) headless, frame by frame.

Every frame is drawn, read back a few frames later without stalling the GPU (app/gpu/readback.py: 8-bit
RGB for PNG and video, the float Frame for EXR) and handed on:

    --out FOLDER     frame-NNNNN.png (or .exr) files, written by processes (app/output/frame_writer.py),
                     each atomically: a frame on disk is finished, so an interrupted run (Ctrl-C, SIGTERM,
                     a crash, kill -9) resumes with the missing frames; the folder's `animation.json`
                     holds a digest of every frame's scene, and frames of another animation are never
                     mixed in or replaced without `--replace`
    --out FILE.mp4   a video encoded in this process from memory, in segments that an interrupted run
                     keeps (app/output/video.py; PyAV, the optional extra `video`); `--keep-frames`
                     writes the PNG frames too, into FILE.mp4.frames/

`--ray [ADDRESS]` spreads the frames over a Ray cluster (app/output/distributed.py).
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

from app.output.atomic import folder_of, write_text
from app.output.frame_writer import FrameWriter, remove_temporaries
from app.output.tasks import frame_attributes, render_frame  # noqa: F401 (importable here)
from app.output.video import VIDEO_SUFFIXES
from app import flags
from app.errors import UserError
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


def scenes_from_args(args):
    """(the Flight, its frames' scenes with the command's look and shading flags)."""
    flight = flight_from_args(args)
    return flight, [dataclasses.replace(s, look=look_from_args(args, s.look), **shading.overrides(args))
                    for s in flight.scenes()]


def digest(scenes: list[Scene]) -> str:
    h = hashlib.sha256()
    for s in scenes:
        h.update(s.to_json().encode())
    return h.hexdigest()


def prepare_folder(folder: Path, scenes: list[Scene], fps: float, replace: bool) -> int:
    """Make `folder` hold this animation's frames: create it, or check that what is there belongs to the
    same frames (animation.json), or with `replace` remove the frames there. The temporaries of a killed
    run are removed. Returns frames removed."""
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
    remove_temporaries(folder)           # of a killed writer (never a finished frame)
    for stale in folder.glob(".animation.*"):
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
def render_frames(order: list[int], scenes: list[Scene], kind: str, sink, gpu: int = 0, passes: str = "auto",
                  precisions: list[str] | None = None, allocate=None) -> None:
    """Render the frames `order` names, in that order, in this process; sink(index, pixels) for each,
    in the same order, as its read-back completes (`kind`: app/gpu/readback.py's KINDS). `precisions`:
    each frame's precision by index ("float" or "double"; default float). `allocate`: where rgb8 frames
    are read into (Readback's)."""
    from app.gpu.context import headless_context
    from app.gpu.pass_choice import resolve
    from app.gpu.readback import Readback
    from app.gpu.renderer import Renderer

    ctx = headless_context(gpu)
    renderer = ring = None
    try:
        for index in order:
            scene = scenes[index]
            if renderer is None:
                renderer = Renderer(ctx, scene.width, scene.height, passes=resolve(ctx, passes))
                ring = Readback(renderer, kind, allocate=allocate)
            renderer.precision = precisions[index] if precisions else "float"
            for tag, pixels in ring.render(scene, index):
                sink(tag, pixels)
        if ring is not None:
            for tag, pixels in ring.drain():
                sink(tag, pixels)
    finally:
        if ring is not None:
            ring.release()
        if renderer is not None:
            renderer.release()
        ctx.release()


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
    p.add_argument("--keep-frames", action="store_true",
                   help="video: also write its frames as PNG files, into FILE.mp4.frames/")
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
    shading.add_shadow_rays_argument(p)
    add_precision_argument(p)  # per frame: auto is double where float32 runs out


#: extensions of files that animate does not write (anything else is a folder's name)
UNWRITABLE_SUFFIXES = (".gif", ".apng", ".webp", ".webm", ".avi", ".flv", ".wmv", ".m4v", ".mpg", ".mpeg", ".ts",
                       ".y4m", ".png", ".exr", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".hdr")


def _check_out(args, out: Path, video: bool) -> None:
    """What --out asks for, checked before any frame: a file type animate writes, PyAV for a video."""
    if out.suffix.lower() in UNWRITABLE_SUFFIXES and not out.is_dir():
        raise UserError(f"cannot write {str(out)!r}: --out takes a video ({', '.join(VIDEO_SUFFIXES)}) or a "
                        f"folder for frame-NNNNN.png or .exr files, not a {out.suffix} file")
    if not video:
        return
    if args.format != "png":
        raise UserError("a video holds 8-bit RGB frames: --format exr needs --out FOLDER")
    try:
        import av  # noqa: F401  (checked before any frame is rendered)
    except ImportError:
        raise UserError("writing a video needs PyAV: pip install -e '.[video]' (or pip install av), "
                            "or give --out FOLDER for PNG frames") from None
    if out.exists() and not args.replace:
        raise UserError(f"{str(out)!r} exists; use --replace to replace it")
    if not folder_of(out).is_dir():
        raise UserError(f"cannot write to {str(out)!r}: folder {str(folder_of(out))!r} does not exist")


def run(args) -> int:
    out = Path(args.out)
    video = out.suffix.lower() in VIDEO_SUFFIXES
    _check_out(args, out, video)
    if args.ray is not None:
        from app.output.distributed import require_ray
        require_ray()   # before anything is rendered or written
    if args.speed is not None and not args.speed > 0:
        raise UserError(f"--speed must be positive, got {args.speed:g}")
    flight, scenes = scenes_from_args(args)
    precisions = [choose_precision(s, args.precision) for s in scenes]     # --precision, frame by frame
    deep = [k for k, p in enumerate(precisions) if p == "double"]
    if args.ray is not None and deep:
        raise UserError(f"{len(deep)} frames (first: {deep[0]}) render in double precision, which runs in "
                        f"this process only: leave out --ray")
    n, size = len(scenes), (scenes[0].width, scenes[0].height)
    if video and (size[0] % 2 or size[1] % 2):
        raise UserError(f"a video needs an even width and height (H.264 in yuv420p), got {size[0]}x{size[1]}")

    plan = _Plan(args, out, video, scenes, precisions, flight.fps)
    print(f"{n} frames ({flight.duration:.2f} s at {flight.fps:g} fps, {flight.timing} timing, keyframes at "
          f"frames {', '.join(map(str, flight.keyframe_frames))}); {plan.kept_text()}; rendering {len(plan.order)}",
          file=sys.stderr, flush=True)
    previous_sigterm = signal.signal(signal.SIGTERM, _interrupt)   # finish the files being written
    try:
        with contextlib.ExitStack() as stack:
            if args.ray is not None and plan.order:   # the cluster's start is not part of the frames' time
                from app.output.distributed import cluster
                stack.enter_context(cluster(args.ray))
            rendered, seconds = _render(args, plan, scenes, precisions)
    finally:
        signal.signal(signal.SIGTERM, previous_sigterm)
    plan.check_complete()
    print(f"rendered {rendered} frames in {seconds:.2f} s"
          + (f" ({rendered / seconds:.2f} fps)" if rendered and seconds > 0 else "")
          + f" into {plan.folder if plan.folder is not None else out}", flush=True)
    if video:
        plan.video.join()
        print(f"wrote {out} ({n} frames, {flight.duration:.2f} s)", flush=True)
    return 0


class _Plan:
    """What a run writes and which frames it renders: the frame files of a folder (or a video's
    --keep-frames), a video's segments, and the frames neither has, in the order to render them."""

    def __init__(self, args, out: Path, video: bool, scenes: list[Scene], precisions: list[str], fps: float):
        n = len(scenes)
        self.scenes = scenes
        self.folder = out.with_name(out.name + ".frames") if video and args.keep_frames else \
            (None if video else out)
        self.video = self.removed = None
        if self.folder is not None:
            self.removed = prepare_folder(self.folder, scenes, fps, args.replace)
            self.paths = [self.folder / frame_name(k, n, args.format) for k in range(n)]
            files = [k for k in range(n) if not self.paths[k].exists()]
        else:
            self.paths, files = [], []
        self.encode: set[int] = set()
        if video:
            from app.output.video import SegmentedVideo, choose_encoder

            self.encoder = choose_encoder()
            identities = [s.to_json() + "\n" + p for s, p in zip(scenes, precisions)]
            self.video = SegmentedVideo(out, identities, fps, (scenes[0].width, scenes[0].height), self.encoder)
            self.kept_segments, _ = self.video.prepare(args.replace)
            self.order = self.video.missing_frames()
            self.encode = set(self.order)
            self.order += [k for k in files if k not in self.encode]     # --keep-frames: PNGs of kept segments
        else:
            self.order = files
        self.write = set(files)

    def kept_text(self) -> str:
        parts = []
        if self.folder is not None:
            parts.append(f"{len(self.scenes) - len(self.write)} on disk kept"
                         + (f", {self.removed} removed (--replace)" if self.removed else ""))
        if self.video is not None:
            e = self.encoder
            how = ", ".join(f"{k} {v}" for k, v in e.options.items())
            parts.append(f"{self.kept_segments} of {len(self.video.paths)} segments kept; {e.codec} ({how}"
                         + (f", {e.threads} threads" if e.threads else "") + ")"
                         + (f", {e.parallel} segments at once" if e.parallel > 1 else ""))
        return "; ".join(parts)

    def kind(self, fmt: str) -> str:
        return "float" if fmt == "exr" else "rgb8"

    def sink(self, writer, bar):
        """sink(index, pixels): the frame to its segment's encoder and to its file, as each needs it."""
        def take(index, pixels):
            if index in self.encode:
                self.video.add(index, pixels)
                bar.update()
            if index in self.write:
                writer.submit(pixels, self.paths[index], frame_attributes(self.scenes[index]), index)
        return take

    def check_complete(self) -> None:
        missing = [p for p in self.paths if not p.exists()]
        if missing:
            raise UserError(f"{len(missing)} frames were not written (first: {missing[0]})")
        if self.video is not None and not self.video.complete():
            raise UserError(f"{sum(not p.exists() for p in self.video.paths)} segments of the video were "
                            f"not written")


def _render(args, plan: _Plan, scenes: list[Scene], precisions: list[str]) -> tuple[int, float]:
    """Render the plan's frames (in this process or over Ray) under one progress bar of all frames,
    each frame in its precision; returns (frames rendered, seconds) until the last is written or encoded."""
    from app.progress import bar as progress_bar

    total, todo = len(scenes), len(plan.order)
    started = time.perf_counter()
    with progress_bar(total, "animate", "frame", initial=total - todo) as bar:
        if args.ray is not None and plan.video is None:   # the workers write the frame files
            if plan.order:
                from app.output.distributed import render_frames as ray_frames
                jobs = [(k, scenes[k], plan.paths[k]) for k in plan.order]
                ray_frames(jobs, args.ray, gpu=args.gpu, gpus_per_task=args.gpus_per_task, passes=args.passes,
                           progress=lambda _result: bar.update())
        else:
            # a frame written as a file only (no segment wants it) counts once it is on disk; the
            # writer's processes start now, while the GL context is made and the shaders compile
            writer = FrameWriter(lambda index: None if index in plan.encode else bar.update()) \
                if plan.write else None
            finished = False
            try:
                sink = plan.sink(writer, bar)
                if args.ray is not None:
                    from app.output.distributed import render_frame_pixels
                    render_frame_pixels([(k, scenes[k]) for k in plan.order], args.ray, gpu=args.gpu,
                                        gpus_per_task=args.gpus_per_task, passes=args.passes,
                                        on_frame=lambda result: sink(result[0], result[1]))
                elif plan.order:
                    # frames for files only are read straight into the writer's shared memory (a video's
                    # encoders hold on to their frames, so theirs are the read-back's own arrays)
                    render_frames(plan.order, scenes, plan.kind(args.format), sink, args.gpu, args.passes,
                                  precisions, allocate=writer.buffer if writer and plan.video is None else None)
                finished = True
            finally:
                try:
                    if writer is not None:
                        writer.close(cancel=not finished)
                finally:
                    if plan.video is not None:
                        plan.video.close()
    return todo, time.perf_counter() - started
