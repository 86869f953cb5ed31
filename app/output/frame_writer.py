"""A flight's frame files, written by a pool of processes while the next frames render.

Encoding a PNG costs far more than rendering its frame (a 1920 x 1080 frame: milliseconds of CPU
against under a millisecond of an H100), and the Python process that renders has one GIL. Frames are
therefore written by WORKERS processes (one per CPU), each encoding one frame at a time, overlapping
each other and the rendering; at most `2 x workers` frames wait in memory.

The processes come from a fork server (multiprocessing's 'forkserver': a fresh interpreter that
imports this module once and forks a worker from itself, never from the process that holds the GL
context), started on a thread as the writer is made, so that their start overlaps the GL context and
the shader compiles. An 8-bit frame travels through a block of shared memory (one per frame in
flight, reused), not through a pipe: the read-back fills the block itself (buffer()), or the frame
is copied in; a Frame (EXR, or PNG from floats) is pickled. A new block is made only while the shared
memory's file system (/dev/shm, a few tens of MB in some containers) has room for every block of the
writer written in full and SHM_RESERVE more: writing past a full tmpfs would kill the process
(SIGBUS). Frames that find no block go to the workers pickled, through the pipe (slower: a copy each
way), and the run says so once on stderr. The workers ignore
SIGINT: on Ctrl-C the run's process stops submitting and waits for the writes under way.

What a frame file holds:
    PNG   8-bit RGB, the pixels app/output/images.py makes of the frame (from the read-back's packed
          bytes, app/gpu/readback.py, or from a Frame), written as every PNG of the package is
          (app/output/png.py: the Sub filter, ISA-L's deflate): the file `render` writes
    EXR   R, G, B, A, Z, steps as app/output/images.py writes them; OpenEXR compresses the file's
          chunks on its own thread pool (OpenImageIO's `exr_threads`)

Each file is written under a hidden temporary name beside it, `.STEM.XXXXXXXX.SUFFIX` (STEM the
frame's, e.g. `.frame-00012.k2j4x8qz.png`), and renamed into place once complete: a frame on disk is
finished, and a run that finds such temporaries (of a run that was killed) removes them
(`TEMP_GLOB`).
"""

from __future__ import annotations

import multiprocessing
import os
import select
import signal
import sys
import threading
import time
from collections import deque
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import shared_memory
from pathlib import Path

import numpy as np

from app.output.images import ImageError, image_format, write_frame, write_png

#: writer processes: one per CPU this process may use (at least 2)
WORKERS = max(2, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 2)
#: a frame's hidden temporary files (its stem, a dot, random letters, its suffix)
TEMP_GLOB = ".frame-*"
#: where multiprocessing's shared memory lives (POSIX shm_open on Linux)
SHM_FOLDER = "/dev/shm"
#: bytes of SHM_FOLDER left free for everything else once the writer's blocks are all written
SHM_RESERVE = 16 << 20


def shm_free() -> int | None:
    """Bytes free in SHM_FOLDER, or None where there is no such file system to ask (no limit known)."""
    try:
        st = os.statvfs(SHM_FOLDER)
    except OSError:
        return None
    return st.f_bavail * st.f_frsize


def write_frame_file(image, path, attributes: dict | None = None) -> Path:
    """A frame file at `path` (.png or .exr), written atomically; `image` is a Frame, or for PNG its
    (H, W, 3) uint8 pixels. Raises ImageError with a one-line reason."""
    path = Path(path)
    fmt = image_format(path)
    prefix = f".{path.stem}."
    if isinstance(image, np.ndarray):
        if fmt != "png":
            raise ValueError(f"8-bit pixels make a PNG frame, not {fmt}")
        return write_png(image, path, attributes, temp_prefix=prefix)
    return write_frame(image, path, attributes, temp_prefix=prefix)


def remove_temporaries(folder: Path) -> int:
    """Remove the frame temporaries a killed run left in `folder`; returns how many."""
    stale = [p for p in folder.glob(TEMP_GLOB) if p.is_file()]
    for p in stale:
        p.unlink(missing_ok=True)
    return len(stale)


# -- the workers' side ------------------------------------------------------------------------------
_attached: dict[str, shared_memory.SharedMemory] = {}   # a worker's blocks, opened once each


def _start_worker(run_pid: int) -> None:
    """A worker ignores Ctrl-C (the run's process handles it) and ends as soon as the run's process
    ends: a killed run leaves no writer behind (a write it cut short leaves a temporary file, which the
    next run removes)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with, args=(run_pid,), name="frame-writer-watch", daemon=True).start()


def _exit_with(pid: int) -> None:
    try:
        fd = os.pidfd_open(pid)
    except (AttributeError, OSError):     # no pidfd (not Linux 5.3+): ask every tenth of a second
        while _alive(pid):
            time.sleep(0.1)
    else:
        select.select([fd], [], [])     # readable once the process has ended
    os._exit(1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
        return True
    except ProcessLookupError:
        return False
    except PermissionError:
        return True


def _ready() -> None:
    """A task that makes a worker start (ProcessPoolExecutor starts its processes on demand)."""


def _write_shared(block: str, shape: tuple, path, attributes: dict | None) -> Path:
    """write_frame_file of the (H, W, 3) uint8 pixels in shared memory block `block`."""
    shm = _attached.get(block)
    if shm is None:
        shm = _attached[block] = shared_memory.SharedMemory(name=block)
    pixels = np.ndarray(shape, np.uint8, buffer=shm.buf)
    try:
        return write_frame_file(pixels, path, attributes)
    finally:
        del pixels                     # no view left on the block


def _pool(workers: int) -> ProcessPoolExecutor:
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload([__name__])       # numpy, ISA-L, OpenImageIO imported once, in the fork server
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_start_worker,
                               initargs=(os.getpid(),))


# -- the run's side -------------------------------------------------------------------------------
class FrameWriter:
    """submit(image, path, attributes, index) queues a write; done(index) is called, in submission
    order, once each frame is on disk. close() waits for the writes under way and drops queued ones
    when cancelling (an interrupt): every frame on disk is complete, none is half-written. The worker
    processes start on a thread as the writer is made (`workers` of them)."""

    def __init__(self, done, workers: int = WORKERS):
        self._workers, self._limit, self._done = workers, 2 * workers, done
        self._pending: deque[tuple[int, Future, shared_memory.SharedMemory | None]] = deque()
        self._free: list[shared_memory.SharedMemory] = []
        self._blocks: list[shared_memory.SharedMemory] = []
        self._warned = False          # the note that shared memory ran short is said once
        self._lent: dict[int, tuple[np.ndarray, shared_memory.SharedMemory]] = {}   # buffer()s not yet submitted
        self._pool: ProcessPoolExecutor | None = None
        self._start_error: BaseException | None = None
        self._starting = threading.Thread(target=self._start, name="frame-writer-start", daemon=True)
        self._starting.start()

    def _start(self) -> None:
        try:
            pool = _pool(self._workers)
            for _ in range(self._workers):   # each submit starts a process; frames queue behind these
                pool.submit(_ready)
            self._pool = pool
        except BaseException as e:   # raised where the first frame is submitted
            self._start_error = e

    def wait_started(self) -> None:
        """Return once the worker processes have started (raises ImageError where they cannot)."""
        self._ready_pool()

    def _ready_pool(self) -> ProcessPoolExecutor:
        self._starting.join()
        if self._pool is None:
            raise ImageError(f"cannot start the frame writer processes: {self._start_error}")
        return self._pool

    def _block(self, nbytes: int) -> shared_memory.SharedMemory | None:
        """A free block of at least `nbytes`, or a new one where the shared memory has room for it and
        for every block the writer holds, each counted in full (a block takes room only as it is
        written), else None."""
        for k, shm in enumerate(self._free):
            if shm.size >= nbytes:
                return self._free.pop(k)
        free = shm_free()
        needed = sum(b.size for b in self._blocks) + nbytes + SHM_RESERVE
        if free is not None and free < needed:
            if not self._warned:
                self._warned = True
                print(f"mandelbulb: note: {SHM_FOLDER} has {free / 2 ** 20:.0f} MiB free, too little for "
                      f"another frame in shared memory ({len(self._blocks)} held, {needed / 2 ** 20:.0f} MiB "
                      f"needed): frames go to the writer processes through pipes (slower)",
                      file=sys.stderr, flush=True)
            return None
        shm = shared_memory.SharedMemory(create=True, size=nbytes)
        self._blocks.append(shm)
        return shm

    def buffer(self, shape: tuple[int, int, int]) -> np.ndarray:
        """An (H, W, 3) uint8 array for the read-back to fill, in a shared memory block where one is
        free or can be made: submitted, it reaches the worker without a copy (else pickled)."""
        shm = self._block(int(np.prod(shape)))
        if shm is None:
            return np.empty(shape, np.uint8)
        pixels = np.ndarray(shape, np.uint8, buffer=shm.buf)
        self._lent[id(pixels)] = (pixels, shm)
        return pixels

    def submit(self, image, path: Path, attributes: dict, index: int) -> None:
        pool = self._ready_pool()
        lent = self._lent.pop(id(image), None)
        if lent is not None and lent[0] is image:
            shm = lent[1]
            future = pool.submit(_write_shared, shm.name, image.shape, path, attributes)
        elif isinstance(image, np.ndarray) and image.dtype == np.uint8 and image.ndim == 3 and \
                (shm := self._block(image.nbytes)) is not None:
            np.ndarray(image.shape, np.uint8, buffer=shm.buf)[...] = image
            future = pool.submit(_write_shared, shm.name, image.shape, path, attributes)
        else:
            shm, future = None, pool.submit(write_frame_file, image, path, attributes)
        self._pending.append((index, future, shm))
        self._collect(block=len(self._pending) > self._limit)

    def _collect(self, block: bool) -> None:
        while self._pending and (block or self._pending[0][1].done()):
            index, future, shm = self._pending.popleft()
            try:
                future.result()            # an ImageError of the write surfaces here
            except BrokenProcessPool:
                raise ImageError("a frame writer process died (killed, or out of memory)") from None
            finally:
                if shm is not None:
                    self._free.append(shm)
            self._done(index)
            block = len(self._pending) > self._limit

    def close(self, cancel: bool = False) -> None:
        self._starting.join()
        try:
            if self._pool is not None:
                self._pool.shutdown(wait=True, cancel_futures=cancel)
            if not cancel:
                while self._pending:
                    self._collect(block=True)
        finally:
            self._pending.clear()
            self._lent.clear()
            for shm in self._blocks:
                try:
                    shm.close()
                except BufferError:      # a caller still holds a buffer(): its mapping goes with it
                    pass
                shm.unlink()
            self._blocks, self._free = [], []
