"""A flight as a video, encoded in this process from the frames in memory (PyAV: FFmpeg's libraries,
bundled in its wheels), in segments that survive an interruption.

The frames are cut into segments of SEGMENT_SECONDS. Each segment is encoded on its own by a fresh
encoder (it starts with a keyframe) into a hidden file beside the output,

    .NAME.seg-KKKKK.DIGEST.mp4      NAME the output's file name, KKKKK the segment's number, DIGEST 16
                                    hex digits of the sha256 of its frames' scenes and the encoder's
                                    settings (segment_digest)

written under a temporary name and renamed once complete. At the end the segments are joined into the
output by copying their packets (no re-encoding), and removed. A killed run leaves its finished
segments: the next run keeps those it would write itself, renders only the frames of the others, and
removes every other file of the output's (unfinished segments, a join cut short, segments of another
flight or other settings). The encoder's settings are fixed, its thread count included, so that the
same frames make the same bytes on any machine: the output of a resumed run is byte for byte the
output of one that ran through.

Encoder (choose_encoder): the first of HARDWARE_ENCODERS that the driver opens, else libx264 (preset
X264_PRESET, CRF X264_CRF, X264_THREADS threads each; as many segments encoded at once as the CPUs
take). Frames are converted to yuv420p with the BT.709 matrix (limited range) and tagged so.
"""

from __future__ import annotations

import hashlib
import json
import os
import queue
import threading
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

from app.model.params import short_repr
from app.output.atomic import atomic_path, folder_of
from app.output.images import ImageError

VIDEO_SUFFIXES = (".mp4", ".mkv", ".mov")
#: a segment's length: the unit an interrupted video resumes by, its keyframe interval, and the unit
#: of the encoders' parallelism: short, so that even a short flight is cut into enough segments to
#: keep every encoder busy (a 3 s flight: 6 segments, `parallel` of them encoded at once), at the
#: price of a keyframe every half second
SEGMENT_SECONDS = 0.5
#: H.264 constant rate factor: 18 is visually lossless for most content (x264's own guidance)
X264_CRF = 18
#: x264's speed against size: veryfast takes a fraction of the default's (medium) CPU time for a
#: little size (measured: docs/what-we-tried.md, "Video encoder")
X264_PRESET = "veryfast"
#: x264 threads per segment; fixed, since x264's output depends on its thread count
X264_THREADS = 4
#: hardware encoders tried first, in order; each is used where the driver opens it
HARDWARE_ENCODERS = ("h264_nvenc",)
#: frames queued for one segment's encoder before the renderer waits for it
QUEUE_FRAMES = 4
#: muxers leave out what varies from run to run (Matroska's random segment UID) and the library's version
BITEXACT = {"fflags": "+bitexact"}
#: segment file format (exact timestamps; the output's own format is chosen by its suffix)
SEGMENT_FORMAT = "mp4"


@dataclass(frozen=True)
class Encoder:
    """One H.264 encoder's settings: codec name, its options, its thread count (0: its own), and how
    many segments are encoded at once."""
    codec: str
    options: dict = field(default_factory=dict)
    threads: int = 0
    parallel: int = 1

    def key(self) -> str:
        """What the bytes of a segment depend on, besides its frames."""
        return json.dumps({"codec": self.codec, "options": self.options, "threads": self.threads,
                           "pix_fmt": "yuv420p", "matrix": "bt709", "format": SEGMENT_FORMAT}, sort_keys=True)


def cpus() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:   # not on Linux
        return os.cpu_count() or 1


def x264() -> Encoder:
    """libx264 (X264_PRESET, X264_CRF) with fixed threads, as many segments at once as the CPUs take."""
    return Encoder("libx264", {"crf": str(X264_CRF), "preset": X264_PRESET}, X264_THREADS,
                   max(1, cpus() // X264_THREADS))


HARDWARE_OPTIONS = {"h264_nvenc": {"preset": "p4", "rc": "vbr", "cq": "19"}}


def opens(codec: str, options: dict) -> bool:
    """Whether an encoder of that name exists and the driver opens it (a hardware encoder needs its
    device: NVENC needs an NVIDIA GPU that has one, which an H100 has not)."""
    import av

    try:
        ctx = av.CodecContext.create(codec, "w")
        ctx.width, ctx.height, ctx.pix_fmt = 256, 256, "yuv420p"
        ctx.time_base = Fraction(1, 30)
        ctx.options = dict(options)
        ctx.open()
        return True
    except Exception:   # PyAV's errors for a missing codec, device or driver are many kinds
        return False


def choose_encoder(hardware: tuple[str, ...] = HARDWARE_ENCODERS) -> Encoder:
    """The first hardware encoder that opens (one segment at a time), else libx264."""
    for codec in hardware:
        options = HARDWARE_OPTIONS.get(codec, {})
        if opens(codec, options):
            return Encoder(codec, options, 0, 1)
    return x264()


def segment_length(fps: float) -> int:
    """Frames per segment at `fps`."""
    return max(1, round(SEGMENT_SECONDS * fps))


def segment_digest(frames: list[str], fps: Fraction, size: tuple[int, int], encoder: Encoder) -> str:
    """16 hex digits that name a segment: its frames (each frame's scene and precision, as text), the
    rate, the size and the encoder's settings."""
    h = hashlib.sha256(json.dumps({"segment": 1, "fps": str(fps), "size": list(size), "encoder": encoder.key()},
                                  sort_keys=True).encode())
    for f in frames:
        h.update(f.encode())
    return h.hexdigest()[:16]


def rate(fps: float) -> Fraction:
    """The frame rate as the container stores it."""
    return Fraction(fps).limit_denominator(1001)


class _SegmentEncoder(threading.Thread):
    """One segment's encoder: frames in order from a queue into its file, renamed into place once
    complete; cancel() stops it and removes the file."""

    def __init__(self, path: Path, count: int, fps: Fraction, size: tuple[int, int], encoder: Encoder,
                 prefix: str):
        super().__init__(name=f"encode-{path.name}", daemon=True)
        self.path, self.count, self.fps, self.size, self.encoder, self.prefix = path, count, fps, size, encoder, prefix
        self.frames: queue.Queue = queue.Queue(maxsize=QUEUE_FRAMES)
        self.cancelled = threading.Event()
        self.error: BaseException | None = None

    def run(self) -> None:
        import av
        from av.video.reformatter import ColorPrimaries, ColorRange, Colorspace, ColorTrc

        try:
            with atomic_path(self.path, prefix=self.prefix) as tmp, \
                    av.open(tmp, mode="w", format=SEGMENT_FORMAT, options=BITEXACT) as container:
                stream = container.add_stream(self.encoder.codec, rate=self.fps)
                stream.width, stream.height = self.size
                stream.pix_fmt = "yuv420p"
                cc = stream.codec_context
                if self.encoder.threads:
                    cc.thread_count = self.encoder.threads
                cc.colorspace, cc.color_range = Colorspace.ITU709, ColorRange.MPEG
                cc.color_primaries, cc.color_trc = ColorPrimaries.BT709, ColorTrc.BT709
                stream.options = dict(self.encoder.options)
                for j in range(self.count):
                    pixels = self.frames.get()
                    if pixels is None or self.cancelled.is_set():
                        raise _Cancelled
                    frame = av.VideoFrame.from_ndarray(pixels, format="rgb24").reformat(
                        format="yuv420p", dst_colorspace=Colorspace.ITU709, dst_color_range=ColorRange.MPEG)
                    frame.pts = j
                    for packet in stream.encode(frame):
                        container.mux(packet)
                for packet in stream.encode():
                    container.mux(packet)
        except _Cancelled:
            pass
        except BaseException as e:   # surfaces in the thread that feeds the encoder
            self.error = e

    def put(self, pixels) -> None:
        while self.is_alive():
            try:
                self.frames.put(pixels, timeout=0.1)
                return
            except queue.Full:
                continue
        self.raise_error()

    def cancel(self) -> None:
        self.cancelled.set()
        try:
            while True:
                self.frames.get_nowait()
        except queue.Empty:
            pass
        try:
            self.frames.put_nowait(None)
        except queue.Full:
            pass

    def raise_error(self) -> None:
        if self.error is not None:
            error, self.error = self.error, None
            raise video_error(error, self.path) from error


class _Cancelled(Exception):
    pass


def video_error(error: BaseException, path: Path) -> BaseException:
    """A one-line ImageError for what writing the video `path` raised: the file system's error or
    PyAV's (av.error.FFmpegError); other exceptions, bugs among them, as they are."""
    from_av = type(error).__module__.split(".")[0] == "av"
    if isinstance(error, ImageError) or not (isinstance(error, OSError) or from_av):
        return error
    reason = getattr(error, "strerror", None) or str(error)
    return ImageError(f"cannot write {short_repr(str(path))}: {reason}")


class SegmentedVideo:
    """The segments of one video: which exist, which frames still need encoding, their encoders, and
    the join.

    `frames` holds each frame's identity as text (its scene's JSON and its precision): a segment's name
    is made from its frames' identities, so a segment is reused exactly when it would come out the same.
    """

    def __init__(self, out: Path, frames: list[str], fps: float, size: tuple[int, int], encoder: Encoder):
        self.out, self.fps, self.size, self.encoder = Path(out), rate(fps), tuple(size), encoder
        n, length = len(frames), segment_length(fps)
        self.ranges = [(a, min(a + length, n)) for a in range(0, n, length)]
        self.paths = [self._segment_path(k, segment_digest(frames[a:b], self.fps, self.size, encoder))
                      for k, (a, b) in enumerate(self.ranges)]
        self._open: dict[int, _SegmentEncoder] = {}
        self._next: dict[int, int] = {}          # segment -> next frame index its encoder takes
        self._early: dict[int, dict[int, object]] = {}   # segment -> frames that came before their turn
        self._handed: list[_SegmentEncoder] = []         # encoders that have all their frames

    # -- names ----------------------------------------------------------------------------------------
    @property
    def folder(self) -> Path:
        return folder_of(self.out)

    def _segment_path(self, k: int, digest: str) -> Path:
        return self.folder / f".{self.out.name}.seg-{k:05d}.{digest}.{SEGMENT_FORMAT}"

    def _own_files(self) -> list[Path]:
        """Every hidden file of this output's: segments and their temporaries, joins cut short."""
        names = (f".{self.out.name}.seg-", f".{self.out.name}.part-")
        return [p for p in self.folder.iterdir() if p.name.startswith(names) and p.is_file()]

    # -- planning -------------------------------------------------------------------------------------
    def prepare(self, replace: bool = False) -> tuple[int, int]:
        """Remove the output's files that this video will not use (all of them with `replace`);
        returns (segments kept, files removed)."""
        keep = set() if replace else set(self.paths)
        removed = 0
        for p in self._own_files():
            if p not in keep:
                p.unlink(missing_ok=True)
                removed += 1
        return sum(p.exists() for p in self.paths), removed

    def segment_of(self, index: int) -> int:
        return next(k for k, (a, b) in enumerate(self.ranges) if a <= index < b)

    def missing_frames(self) -> list[int]:
        """The frames of the segments not on disk, in the order to render them: the segments are taken
        `encoder.parallel` at a time and their frames interleaved, so that as many encoders run at once
        without holding more than a few frames each."""
        todo = [k for k, p in enumerate(self.paths) if not p.exists()]
        order = []
        for g in range(0, len(todo), self.encoder.parallel):
            group = [self.ranges[k] for k in todo[g:g + self.encoder.parallel]]
            for j in range(max(b - a for a, b in group)):
                order += [a + j for a, b in group if a + j < b]
        return order

    # -- encoding -------------------------------------------------------------------------------------
    def add(self, index: int, pixels) -> None:
        """Frame `index`, (H, W, 3) uint8 RGB, for its segment's encoder; frames of a segment may come
        in any order (they are encoded in order)."""
        k = self.segment_of(index)
        a, b = self.ranges[k]
        if k not in self._open:
            self._open[k] = _SegmentEncoder(self.paths[k], b - a, self.fps, self.size, self.encoder,
                                            prefix=f".{self.out.name}.seg-{k:05d}.part-")
            self._open[k].start()
            self._next[k], self._early[k] = a, {}
        self._early[k][index] = pixels
        encoder = self._open[k]
        while self._next[k] in self._early[k]:
            encoder.put(self._early[k].pop(self._next[k]))
            self._next[k] += 1
        if self._next[k] == b:       # every frame handed over: the encoder finishes on its own
            self._finished(k)

    def _finished(self, k: int) -> None:
        self._handed.append(self._open.pop(k))
        del self._next[k], self._early[k]
        for encoder in [e for e in self._handed if not e.is_alive()]:
            self._handed.remove(encoder)
            encoder.raise_error()

    def close(self) -> None:
        """Wait for the encoders that have all their frames (they finish their segments) and stop those
        that have not (an interrupt: their segments are not written); an encoder's error is raised here."""
        for encoder in self._open.values():
            encoder.cancel()
        for encoder in [*self._open.values(), *self._handed]:
            encoder.join()
        self._open.clear()
        handed, self._handed = self._handed, []
        for encoder in handed:
            encoder.raise_error()

    # -- the output -----------------------------------------------------------------------------------
    def complete(self) -> bool:
        return all(p.exists() for p in self.paths)

    def join(self) -> None:
        """The segments' packets, in order, into the output (written under a temporary name and renamed
        into place once complete); the segments removed. Raises ImageError with a one-line reason."""
        try:
            self._join()
        except Exception as e:
            raise video_error(e, self.out) from e

    def _join(self) -> None:
        import av

        with atomic_path(self.out, prefix=f".{self.out.name}.part-") as tmp, av.open(tmp, mode="w", options=BITEXACT) as output:
            stream = None
            for (first, _), path in zip(self.ranges, self.paths):
                with av.open(str(path)) as segment:
                    source = segment.streams.video[0]
                    if stream is None:
                        stream = output.add_stream_from_template(source)
                    offset = round(Fraction(first) / (self.fps * source.time_base))   # in the segment's ticks
                    for packet in segment.demux(source):
                        if packet.dts is None:    # the demuxer's empty packet at the end
                            continue
                        packet.pts += offset
                        packet.dts += offset
                        packet.stream = stream
                        output.mux(packet)
        for p in self.paths:
            p.unlink(missing_ok=True)
