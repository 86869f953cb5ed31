"""A mesh export's file, from the pieces of its checkpoint (app/output/mesh_slabs.py), in bounded memory.

Binary STL and PLY are streamed: each piece's triangles go to the file as they are read, so the memory is a
few pieces (O(N^2)) whatever the surface's size. trimesh writes STL's triangles: each piece, with the
vertices of the piece before it that its triangles use, goes through trimesh's own STL export and its records
are appended (an STL record is one triangle, its normal and corners, independent of the others); only the
triangle count in the header is patched at the end. PLY lists every vertex before the first face, with both
counts in its header, which trimesh's exporter can only write for a whole mesh in memory; `write_ply` is a
writer of our own for that reason: trimesh's header (from a one-triangle mesh of the same properties, with the
counts put in) and trimesh's record layout (float32 position and normal, RGBA bytes; a uchar count and three
int32 indices a face), filled piece by piece. tests/output/test_mesh_files.py checks both against trimesh's
write of the whole mesh, byte for byte.

A vertex's normal (for its colour) is trimesh's angle-weighted mean of its triangles' normals: its triangles
all lie in its own pair and the next, and trimesh sums them in the order of the triangles, so the normal of a
piece's vertex from those two pairs alone is the whole mesh's to the bit.

GLB and OBJ, and the whole-mesh steps (--largest, --max-triangles), take the whole mesh (`whole_mesh`).

Watertight (`EdgeCheck`): every edge has exactly two triangles, which run it in opposite directions (closed
and consistently oriented), checked piece by piece: an edge not yet matched is kept only while it may lie on
the last pair's upper plane, where the next pair may match it.
"""

from __future__ import annotations

import numpy as np

#: trimesh's PLY records (trimesh/exchange/ply.py export_ply)
PLY_VERTEX = np.dtype([("vertex", "<f4", (3,))])
PLY_COLOURED_VERTEX = np.dtype([("vertex", "<f4", (3,)), ("normals", "<f4", (3,)), ("rgba", "<u1", (4,))])
PLY_FACE = np.dtype([("count", "<u1"), ("index", "<i4", (3,))])
STL_HEADER = 84           # 80 bytes, then the uint32 triangle count


def encode_colours(albedo: np.ndarray, suffix: str) -> np.ndarray:
    """RGBA bytes (n, 4) of linear albedos (n, 3): sRGB-encoded for PLY, what viewers show; linear for
    glTF, whose COLOR_0 is linear by its specification."""
    c = np.clip(albedo.astype(np.float64), 0.0, 1.0)
    if suffix == ".ply":
        c = np.where(c >= 0.0031308, 1.055 * c ** (1 / 2.4) - 0.055, 12.92 * c)     # IEC 61966-2-1
    rgba = np.full((len(c), 4), 255, np.uint8)
    rgba[:, :3] = np.round(255 * c).astype(np.uint8)
    return rgba


class Pieces:
    """The pieces of a finished checkpoint (`store`, app/output/mesh_slabs.py SlabStore) on `grid`, read
    back in order: (world vertices float64, triangles int64 into all vertices, number of the first vertex);
    progress() after each piece read."""

    def __init__(self, store, grid, progress=None):
        self.store, self.grid, self.progress = store, grid, progress
        self.vertices = sum(nv for nv, _ in store.sizes)
        self.triangles = sum(nf for _, nf in store.sizes)

    def __iter__(self):
        first = 0
        for k in range(1, self.store.done + 1):
            v, f = self.store.load(k)
            yield self.grid.piece_world(k, v), f.astype(np.int64), first
            first += len(v)
            if self.progress:
                self.progress()


def whole_mesh(pieces: Pieces):
    """The trimesh.Trimesh of all the pieces."""
    import trimesh

    vertices, faces = [np.zeros((0, 3))], [np.zeros((0, 3), np.int64)]
    for v, f, _ in pieces:
        vertices.append(v)
        faces.append(f)
    return trimesh.Trimesh(np.concatenate(vertices), np.concatenate(faces), process=False)


def write_stl(path, pieces: Pieces, edges: "EdgeCheck | None" = None) -> None:
    """Binary STL of the pieces, streamed (trimesh's records, piece by piece)."""
    import trimesh
    from trimesh.exchange.stl import export_stl

    before, start = np.zeros((0, 3)), 0                 # the piece before: its vertices and first number
    with open(path, "wb") as file:
        file.write(bytes(STL_HEADER))
        for v, f, first in pieces:
            window = np.concatenate([before, v])
            file.write(export_stl(trimesh.Trimesh(window, f - start, process=False))[STL_HEADER:])
            if edges is not None:
                edges.add(f, first)
            before, start = v, first
        file.seek(STL_HEADER - 4)
        file.write(np.uint32(pieces.triangles).tobytes())


def with_normals(pieces: Pieces):
    """(world vertices, their vertex normals, triangles, first number) of each piece: a piece's normals
    from its own triangles and the next piece's."""
    import trimesh

    it = iter(pieces)
    before = (np.zeros((0, 3)), np.zeros((0, 3), np.int64), 0)
    current = next(it, None)
    while current is not None:
        after = next(it, None)
        v, f, first = current
        parts = [before[0], v] + ([after[0]] if after else [])
        faces = np.concatenate([f] + ([after[1]] if after else [])) - before[2]
        m = trimesh.Trimesh(np.concatenate(parts), faces, process=False)
        normals = m.vertex_normals[len(before[0]):len(before[0]) + len(v)]
        yield v, normals, f, first
        before, current = current, after


def ply_header(vertices: int, triangles: int, coloured: bool) -> bytes:
    """trimesh's binary PLY header for a mesh of these counts, with vertex normals and colours or without."""
    import trimesh
    from trimesh.exchange.ply import export_ply

    m = trimesh.Trimesh([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False)
    if coloured:
        m.vertex_normals                                  # noqa: B018 (in the cache: trimesh then writes them)
        m.visual.vertex_colors = np.full((3, 4), 255, np.uint8)
    data = export_ply(m)
    header = data[:data.index(b"end_header\n") + len(b"end_header\n")]
    for element, old, new in ((b"vertex", 3, vertices), (b"face", 1, triangles)):
        line = b"element %s %d\n" % (element, old)
        assert header.count(line) == 1, header
        header = header.replace(line, b"element %s %d\n" % (element, new))
    return header


def write_ply(path, pieces: Pieces, colours=None, edges: "EdgeCheck | None" = None) -> None:
    """Binary PLY of the pieces, streamed: every vertex (with `colours(vertices, normals)` -> RGBA bytes
    where given, and the normals they were taken with), then every face."""
    with open(path, "wb") as file:
        file.write(ply_header(pieces.vertices, pieces.triangles, colours is not None))
        if colours is None:
            for v, _, _ in pieces:
                record = np.zeros(len(v), PLY_VERTEX)
                record["vertex"] = v
                file.write(record.tobytes())
        else:
            for v, normals, _, _ in with_normals(pieces):
                record = np.zeros(len(v), PLY_COLOURED_VERTEX)
                record["vertex"], record["normals"], record["rgba"] = v, normals, colours(v, normals)
                file.write(record.tobytes())
        for _, f, first in pieces:
            record = np.zeros(len(f), PLY_FACE)
            record["count"], record["index"] = 3, f
            file.write(record.tobytes())
            if edges is not None:
                edges.add(f, first)


class EdgeCheck:
    """Whether the triangles given piece by piece (`add`) close up, consistently oriented (the module's
    rule); `watertight` once all are given.

    An edge a -> b is the number (min(a, b) << 32 | max(a, b)) << 1 | (a < b), indices below 2^31: sorted,
    an edge's two triangles lie side by side, the one that runs it upwards right after the other; a number
    alone is an open edge."""

    def __init__(self):
        self.open = np.zeros(0, np.uint64)            # edges not yet matched
        self.broken = False

    def add(self, faces: np.ndarray, first: int) -> None:
        """A piece's triangles, `first` the number of its first vertex: an edge left open below it has
        no triangle to come."""
        f = faces.astype(np.uint64)
        a, b = f.ravel(), f[:, [1, 2, 0]].ravel()
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        edges = np.sort(np.concatenate([self.open, (lo << np.uint64(32) | hi) << np.uint64(1) | (a < b)]))
        if not len(edges):
            return
        undirected = edges >> np.uint64(1)
        starts = np.flatnonzero(np.concatenate([[True], undirected[1:] != undirected[:-1]]))
        sizes = np.diff(np.append(starts, len(edges)))
        pairs = starts[sizes == 2]
        if np.any(sizes > 2) or np.any(edges[pairs + 1] != edges[pairs] + np.uint64(1)):
            self.broken = True                              # three triangles on an edge, or two the same way
        self.open = edges[starts[sizes == 1]]
        if np.any(self.open >> np.uint64(33) < np.uint64(first)):
            self.broken = True                              # no later triangle can reach it

    @property
    def watertight(self) -> bool:
        return not self.broken and len(self.open) == 0
