"""A flight's frame files, written by threads while the next frames render.

Encoding a PNG costs far more than rendering its frame (a 1920 x 1080 frame: tenths of a second of
CPU against about a millisecond of an H100), so frames are written by a pool of threads, one per CPU
(OpenImageIO releases the GIL while it encodes), overlapping each other and the rendering; at most
`2 x threads` frames wait in memory.

What a frame file holds:
    PNG   8-bit RGB, the pixels app/output/images.py makes of the frame (from the read-back's packed
          bytes, app/gpu/readback.py, or from a Frame), compressed with zlib level 1 and the Sub row
          filter (PNG_OPTIONS): the same pixels as `render`'s PNG in a slightly larger file
    EXR   R, G, B, A, Z, steps as app/output/images.py writes them; OpenEXR compresses the file's
          chunks on its own thread pool (OpenImageIO's `exr_threads`, one thread per CPU)

Each file is written under a hidden temporary name beside it, `.STEM.XXXXXXXX.SUFFIX` (STEM the
frame's, e.g. `.frame-00012.k2j4x8qz.png`), and renamed into place once complete: a frame on disk is
finished, and a run that finds such temporaries (of a run that was killed) removes them
(`TEMP_GLOB`).
"""

from __future__ import annotations

import os
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from app.model.params import short_repr
from app.output.atomic import atomic_path
from app.output.images import ImageError, frame_to_imagebuf, image_format

#: writer threads: one per CPU this process may use (at least 2)
THREADS = max(2, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 2)
#: PNG frames: zlib level 1 (OpenImageIO's default is 6) and the Sub filter alone (libpng's default
#: tries all five on every row): the same pixels, written in a fraction of the time, in a few per cent
#: more bytes (measured: docs/what-we-tried.md, "PNG frames")
PNG_OPTIONS = {"png:compressionLevel": 1, "png:filter": 16}   # 16: PNG_FILTER_SUB
#: a frame's hidden temporary files (its stem, a dot, random letters, its suffix)
TEMP_GLOB = ".frame-*"


def frame_imagebuf(image, fmt: str) -> oiio.ImageBuf:
    """The ImageBuf of a frame: `image` is a Frame, or for PNG its (H, W, 3) uint8 pixels."""
    if not isinstance(image, np.ndarray):
        return frame_to_imagebuf(image, fmt)
    if fmt != "png" or image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"pixels of shape {image.shape} and type {image.dtype} are no 8-bit RGB frame for {fmt}")
    h, w, _ = image.shape
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, 3, oiio.UINT8))
    buf.set_pixels(oiio.ROI(0, w, 0, h), np.ascontiguousarray(image))
    return buf


def write_frame_file(image, path, attributes: dict | None = None) -> Path:
    """A frame file at `path` (.png or .exr), written atomically; `image` as frame_imagebuf takes it.
    Raises ImageError with a one-line reason."""
    path = Path(path)
    fmt = image_format(path)
    buf = frame_imagebuf(image, fmt)
    for k, v in {**(attributes or {}), **(PNG_OPTIONS if fmt == "png" else {})}.items():
        buf.specmod().attribute(k, v)
    shown = short_repr(str(path))
    try:
        with atomic_path(path, prefix=f".{path.stem}.") as tmp:
            if not buf.write(tmp, fmt) or buf.has_error:
                raise ImageError(f"cannot write {shown}: {buf.geterror() or oiio.geterror()}")
    except OSError as e:
        raise ImageError(f"cannot write {shown}: {e.strerror or e}") from None
    return path


def remove_temporaries(folder: Path) -> int:
    """Remove the frame temporaries a killed run left in `folder`; returns how many."""
    stale = [p for p in folder.glob(TEMP_GLOB) if p.is_file()]
    for p in stale:
        p.unlink(missing_ok=True)
    return len(stale)


class FrameWriter:
    """submit(image, path, attributes, index) queues a write; done(index) is called, in submission
    order, once each frame is on disk. close() waits for the writes under way and drops queued ones
    when cancelling (an interrupt): every frame on disk is complete, none is half-written."""

    def __init__(self, done, threads: int = THREADS):
        self._pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="frame-writer")
        self._pending: deque[tuple[int, Future]] = deque()
        self._done, self._limit = done, 2 * threads

    def submit(self, image, path: Path, attributes: dict, index: int) -> None:
        self._pending.append((index, self._pool.submit(write_frame_file, image, path, attributes)))
        self._collect(block=len(self._pending) > self._limit)

    def _collect(self, block: bool) -> None:
        while self._pending and (block or self._pending[0][1].done()):
            index, future = self._pending.popleft()
            future.result()            # an ImageError of the write surfaces here
            self._done(index)
            block = len(self._pending) > self._limit

    def close(self, cancel: bool = False) -> None:
        self._pool.shutdown(wait=True, cancel_futures=cancel)
        if not cancel:
            while self._pending:
                self._collect(block=True)
