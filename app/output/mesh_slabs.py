"""A mesh export's geometry, slab pair by slab pair, and its checkpoint.

scikit-image's marching cubes extracts the level set from each block of two adjacent z-slabs of the grid
(`pieces`); blocks k-1..k and k..k+1 share plane k, and a vertex there lies on a grid edge of that plane that
both blocks compute from the same two samples in the same way, so its float32 coordinates are equal to the bit
and key the merge: the upper block reuses the lower block's vertex (`Seam`). Pair k's piece is the vertices it
adds, as scikit-image gives them (float32 grid coordinates, z 0 or 1 on the pair's planes or between), and its
triangles as indices into all the vertices so far (int32). A piece's world coordinates are
origin + step * (v + (0, 0, k - 1)) in float64 (`Grid.world`); its triangles refer to its own vertices and to
those of the piece before it, never further back.

The checkpoint (`SlabStore`, app/output/checkpoint.py's folder `.NAME.DIGEST.mesh` beside the output) keeps
every finished piece as two .npy files, so that a run stopped at any moment (Ctrl-C, SIGTERM, kill -9)
resumes after the last piece it finished: the seam is rebuilt from that piece's vertices on its upper plane,
which are the bits the uninterrupted run kept. The writers then read the pieces back in order
(app/output/mesh_files.py), so a resumed export's file is byte for byte an uninterrupted one's. On disk the
checkpoint takes about 18 bytes a triangle (12 for its indices, 6 for its share of the vertices).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.errors import UserError
from app.output.checkpoint import LOCK, Kind, Store, open_checkpoint, remove_path

#: samples closer to the level than this (in voxels) are moved off it, and samples farther than SPAN
#: voxels from it are moved to SPAN, so that every vertex lies inside its grid edge by at least
#: NUDGE / (2 SPAN) of a voxel: far more than float32's rounding of the vertex's grid coordinates
#: (marching cubes returns float32), up to 4096 (5e-4 there). Its coordinates then tell plane vertices
#: from edge vertices, and two plane vertices apart, exactly. Where the DE is 1-Lipschitz, the samples
#: of an edge the level crosses are within a voxel of it, and SPAN changes nothing; it binds where the
#: DE jumps (inside the set, where the escape count changes), whose vertex positions it moves.
NUDGE = 1e-2
SPAN = 2.0
#: the layout of a checkpoint folder (part of its digest: a new layout never resumes an old one)
CHECKPOINT_LAYOUT = 2
MANIFEST = "mesh.json"
MESH = Kind(".mesh", MANIFEST, "mesh", "exporting this mesh", "slabs", "*-f.npy")
#: a piece's triangles are int32 indices (what PLY stores): this many vertices at most
MAX_VERTICES = 2 ** 31 - 1


@dataclass(frozen=True)
class Grid:
    """Sample (i, j, k) lies at origin + step * (i, j, k), i < counts[0], j < counts[1], k < counts[2]."""
    origin: tuple[float, float, float]
    step: float
    counts: tuple[int, int, int]

    def world(self, ijk: np.ndarray) -> np.ndarray:
        return np.asarray(self.origin) + self.step * ijk

    def piece_world(self, k: int, v: np.ndarray) -> np.ndarray:
        """Pair k's piece's vertices (float32 grid coordinates within the pair) in world units, float64."""
        return self.world(v.astype(np.float64) + (0.0, 0.0, k - 1))


def prepare(slab: np.ndarray, level: float, step: float, face: bool) -> np.ndarray:
    """A slab ready for marching cubes: values within NUDGE voxels of the level moved above it, values
    beyond SPAN voxels moved to SPAN, and the grid's outer faces (its edge rows and columns, and the
    whole slab on the first and last planes) at least one voxel above it, so that the surface is closed
    on the box."""
    s = np.clip(slab, level - SPAN * step, level + SPAN * step)
    s = np.where(np.abs(s - level) < NUDGE * step, np.float32(level + NUDGE * step), s).astype("f4")
    floor = np.float32(level + step)
    if face:
        return np.maximum(s, floor)
    for edge in (s[0], s[-1], s[:, 0], s[:, -1]):
        np.maximum(edge, floor, out=edge)
    return s


def _keys(xy: np.ndarray) -> np.ndarray:
    """A plane vertex's exact float32 (x, y) as one integer."""
    return np.ascontiguousarray(xy, dtype="f4").view("u8").ravel()


class Seam:
    """The vertices of the last pair on its upper plane (sorted by key, with their indices) and the count
    of vertices so far: what the next pair joins to."""

    def __init__(self, count: int = 0):
        self.keys, self.index, self.count = np.zeros(0, "u8"), np.zeros(0, np.int64), count

    @classmethod
    def after(cls, v: np.ndarray, first: int) -> "Seam":
        """The seam above a piece with vertices `v`, numbered from `first`."""
        seam = cls(first + len(v))
        upper = np.flatnonzero(v[:, 2] == 1.0)
        keys = _keys(v[upper, :2])
        order = np.argsort(keys)
        seam.keys, seam.index = keys[order], first + upper[order]
        return seam

    def join(self, k: int, v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pair k's marching cubes output (vertices in pair coordinates, triangles into them) as its piece:
        the vertices it adds and its triangles into all vertices so far; the seam moves up to plane k."""
        on_lower = v[:, 2] == 0.0
        index = np.empty(len(v), np.int64)
        keys = _keys(v[on_lower, :2])
        at = np.minimum(np.searchsorted(self.keys, keys), max(len(self.keys) - 1, 0))
        if len(keys) and (len(self.keys) == 0 or np.any(self.keys[at] != keys)):
            raise RuntimeError(f"mesh seam at plane {k - 1}: a vertex there has no twin in the pair below")
        index[on_lower] = self.index[at] if len(keys) else 0
        fresh = ~on_lower
        added = int(fresh.sum())
        if self.count + added > MAX_VERTICES:
            raise UserError(f"the mesh has more than {MAX_VERTICES} vertices: give a smaller --resolution")
        index[fresh] = self.count + np.arange(added)
        piece_v = np.ascontiguousarray(v[fresh], dtype="f4")
        first, self.count = self.count, self.count + added
        after = Seam.after(piece_v, first)
        if len(np.unique(after.keys)) != len(after.keys):
            raise RuntimeError(f"mesh seam at plane {k}: two vertices share a position")
        self.keys, self.index = after.keys, after.index
        return piece_v, index[f].astype(np.int32)


def empty_piece() -> tuple[np.ndarray, np.ndarray]:
    return np.zeros((0, 3), "f4"), np.zeros((0, 3), np.int32)


#: a slab of at least this many samples is marched in parallel (below it a process's start costs more)
PARALLEL_SAMPLES = 256 * 256
#: the fewest CPUs that march in parallel: with fewer the workers share them with the main process,
#: which samples, joins and writes (docs/rendering/mesh.md)
PARALLEL_CPUS = 4


def marching_workers(grid: Grid, cpus: int | None = None) -> int:
    """Processes for an export's marching cubes: one per CPU this process may use (`cpus`, default
    the affinity's), on slabs of at least PARALLEL_SAMPLES samples with at least PARALLEL_CPUS CPUs;
    else 1 (marched in this process)."""
    import os

    if cpus is None:
        cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    if grid.counts[0] * grid.counts[1] < PARALLEL_SAMPLES or cpus < PARALLEL_CPUS:
        return 1
    return cpus


def march_block(block: np.ndarray, level: float) -> tuple[np.ndarray, np.ndarray]:
    """Marching cubes of one block of two slabs: (vertices in block coordinates, triangles)."""
    from skimage.measure import marching_cubes

    v, f, _, _ = marching_cubes(block, level, method="lewiner", gradient_direction="descent")
    return v, f


def _blocks(slabs, grid: Grid, level: float, start: int):
    """(k, the block of planes k-1 and k, prepared; None where the level does not cross it) for k >= start."""
    nz = grid.counts[2]
    below = prepare(slabs(start - 1), level, grid.step, start - 1 == 0)
    for k in range(start, nz):
        above = prepare(slabs(k), level, grid.step, k == nz - 1)
        block = np.stack([below, above], axis=2)
        below = above
        yield k, (block if block.min() < level < block.max() else None)


def pieces(slabs, grid: Grid, level: float, start: int = 1, seam: Seam | None = None, workers: int = 1):
    """(k, vertices, triangles) of each pair k >= start of the field that `slabs(k)` gives plane by plane
    (float32 (nx, ny)), joined at `seam` (the one above pair start - 1; a new one for start 1).

    scikit-image's marching cubes holds the GIL, so with workers > 1 the blocks are marched by that many
    processes (multiprocessing's forkserver: fresh interpreters, never forks of a process holding a GL
    context), at most 2 x workers blocks in flight; the pieces are joined in order as they come back,
    the same pieces as with one worker. `marching_workers` says how many an export uses."""
    seam = seam or Seam()
    if workers <= 1:
        for k, block in _blocks(slabs, grid, level, start):
            if block is None:
                seam = Seam(seam.count)
                yield (k, *empty_piece())
            else:
                yield (k, *seam.join(k, *march_block(block, level)))
        return
    import multiprocessing
    from collections import deque
    from concurrent.futures import ProcessPoolExecutor

    pending = deque()
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("forkserver"),
                               initializer=_ignore_interrupts)

    def drain(limit: int):
        nonlocal seam
        while len(pending) > limit:
            k, future = pending.popleft()
            if future is None:
                seam = Seam(seam.count)
                yield (k, *empty_piece())
            else:
                yield (k, *seam.join(k, *future.result()))

    try:
        for k, block in _blocks(slabs, grid, level, start):
            pending.append((k, None if block is None else pool.submit(march_block, block, level)))
            yield from drain(2 * workers)
        yield from drain(0)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _ignore_interrupts() -> None:
    """A marching process leaves Ctrl-C to the export, which stops, keeps its checkpoint and says so."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


# -- the checkpoint --------------------------------------------------------------------------------
class SlabStore(Store):
    """A mesh export's checkpoint folder: the pieces of pairs 1..done (`save`, `load`, `sizes`), the
    partial output file (`partial`) and its lock. `open` finds, resumes or removes earlier ones."""

    def __init__(self, folder: Path, lock_fd: int, pairs: int):
        self.folder, self._lock, self.pairs = folder, lock_fd, pairs
        self.sizes: list[tuple[int, int]] = []       # (vertices, triangles) of pairs 1, 2, ...
        self.resumed = 0

    @property
    def done(self) -> int:
        return len(self.sizes)

    @classmethod
    def open(cls, out, settings: dict, pairs: int, say=None) -> "SlabStore":
        """The checkpoint of `out` for `settings` (mesh_settings): resumed where one is left (say() tells
        how many slabs it holds), else new; a left-over one of `out` with other settings is removed."""
        say = say or (lambda text: None)
        folder, lock_fd, kept = open_checkpoint(MESH, out, settings, pairs, CHECKPOINT_LAYOUT, say)
        store = cls(folder, lock_fd, pairs)
        if kept:
            store._find_pieces()
            if store.done:
                say(f"resuming {out} from its checkpoint {folder.name}: {store.done} of {pairs} slabs are done")
        return store

    def partial(self, suffix: str) -> Path:
        """The output file while it is written (renamed into place once complete)."""
        return self.folder / f"partial{suffix}"

    def _path(self, k: int, what: str) -> Path:
        return self.folder / f"{k:05d}-{what}.npy"

    def _find_pieces(self) -> None:
        """The complete pieces of pairs 1, 2, ... up to the first missing one; anything else of an earlier
        run (temporary files, pieces after a gap) is removed."""
        keep = {MANIFEST, LOCK}
        for k in range(1, self.pairs + 1):
            nv = _rows(self._path(k, "v"), np.float32)
            nf = _rows(self._path(k, "f"), np.int32)
            if nv is None or nf is None:
                break
            self.sizes.append((nv, nf))
            keep |= {self._path(k, "v").name, self._path(k, "f").name}
        for path in self.folder.iterdir():
            if path.name not in keep:
                remove_path(path)
        self.resumed = self.done

    def seam(self) -> Seam:
        """The seam above the last finished pair."""
        if not self.done:
            return Seam()
        v, _ = self.load(self.done)
        return Seam.after(v, sum(nv for nv, _ in self.sizes) - len(v))

    def save(self, k: int, v: np.ndarray, f: np.ndarray) -> None:
        """Pair k's piece (k = done + 1): the triangles last, so a piece is complete or absent."""
        assert k == self.done + 1
        for what, a in (("v", v), ("f", f)):
            self.save_array(self._path(k, what), a)
        self.sizes.append((len(v), len(f)))

    def load(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        return (np.load(self._path(k, "v"), allow_pickle=False), np.load(self._path(k, "f"), allow_pickle=False))


def _rows(path: Path, dtype) -> int | None:
    """The rows of a complete .npy file of (rows, 3) `dtype`, or None."""
    with contextlib.suppress(Exception), open(path, "rb") as f:
        read_header = {(1, 0): np.lib.format.read_array_header_1_0,
                       (2, 0): np.lib.format.read_array_header_2_0}[np.lib.format.read_magic(f)]
        shape, fortran, kind = read_header(f)
        if len(shape) == 2 and shape[1] == 3 and kind == np.dtype(dtype) and not fortran and \
                path.stat().st_size == f.tell() + shape[0] * 3 * kind.itemsize:
            return shape[0]
    return None
