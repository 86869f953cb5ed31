"""app/output/mesh_files.py and mesh_slabs.py without a GPU: the streamed STL and PLY are trimesh's writes of
the whole mesh byte for byte and read back as the same mesh; the edge check is trimesh's watertightness (and
orientation) on closed and broken meshes; a checkpoint resumed at any pair gives the uninterrupted pieces."""

import os

import numpy as np
import pytest
import trimesh

from app.output import mesh_files, mesh_slabs
from app.output.mesh_slabs import Grid, SlabStore

GRID = Grid((-1.0, -1.0, -1.0), 2.0 / 30, (31, 29, 27))
LEVEL = 0.05
SETTINGS = {"field": "two blobs and a wave"}


def field() -> np.ndarray:
    """Two overlapping spheres rippled along z (a saddle) and a small one apart, float32 (nx, ny, nz)."""
    i, j, k = np.meshgrid(*(np.arange(n) for n in GRID.counts), indexing="ij")
    p = GRID.world(np.stack([i, j, k], axis=-1))
    d = np.minimum(np.linalg.norm(p - (0.3, 0, 0), axis=-1), np.linalg.norm(p + (0.3, 0.1, 0), axis=-1)) - 0.4
    apart = np.linalg.norm(p - (0.7, 0.7, -0.7), axis=-1) - 0.15
    return np.minimum(d + 0.1 * np.sin(7 * p[..., 2]), apart).astype("f4")


@pytest.fixture(scope="module")
def samples():
    return field()


def filled_store(tmp_path, samples, name="m.stl") -> SlabStore:
    store = SlabStore.open(tmp_path / name, SETTINGS, GRID.counts[2] - 1)
    for k, v, f in mesh_slabs.pieces(lambda n: samples[:, :, n], GRID, LEVEL):
        store.save(k, v, f)
    return store


def albedo(points):
    """A colour that varies over the surface, for the colour path without a GPU."""
    return (np.abs(np.sin(5 * points)) * 0.9 + 0.05).astype("f4")


def colours(v, n):
    return mesh_files.encode_colours(albedo(v - 0.02 * n), ".ply")


def test_streamed_stl_and_ply_are_trimesh_whole_mesh_writes_byte_for_byte(tmp_path, samples):
    store = filled_store(tmp_path, samples)
    parts = mesh_files.Pieces(store, GRID)
    whole = mesh_files.whole_mesh(parts)
    assert len(whole.faces) == parts.triangles > 1000 and len(whole.vertices) == parts.vertices
    assert len(whole.split(only_watertight=False)) == 2

    mesh_files.write_stl(tmp_path / "streamed.stl", parts)
    whole.export(tmp_path / "whole.stl")
    assert (tmp_path / "streamed.stl").read_bytes() == (tmp_path / "whole.stl").read_bytes()

    mesh_files.write_ply(tmp_path / "plain.ply", parts)
    mesh_files.whole_mesh(parts).export(tmp_path / "plain-whole.ply")
    assert (tmp_path / "plain.ply").read_bytes() == (tmp_path / "plain-whole.ply").read_bytes()

    mesh_files.write_ply(tmp_path / "coloured.ply", parts, colours)
    whole.visual.vertex_colors = colours(whole.vertices, whole.vertex_normals)
    whole.export(tmp_path / "coloured-whole.ply")
    assert (tmp_path / "coloured.ply").read_bytes() == (tmp_path / "coloured-whole.ply").read_bytes()

    back = trimesh.load(tmp_path / "coloured.ply", process=False)
    assert np.array_equal(back.faces, whole.faces)
    assert np.array_equal(back.vertices, whole.vertices.astype("f4"))
    assert len(np.unique(back.visual.vertex_colors, axis=0)) > 50
    store.remove()


def test_the_edge_check_is_trimesh_watertight_and_winding_consistent(tmp_path, samples):
    store = filled_store(tmp_path, samples)
    parts = mesh_files.Pieces(store, GRID)
    whole = mesh_files.whole_mesh(parts)
    assert whole.is_watertight and whole.is_winding_consistent

    def check(faces_of_pieces):
        edges = mesh_files.EdgeCheck()
        for (_, _, first), f in zip(parts, faces_of_pieces):
            edges.add(f, first)
        return edges.watertight

    faces = [f for _, f, _ in parts]
    assert check(faces)
    middle = next(i for i, f in enumerate(faces) if len(f) > 100 and i > 5)
    holed = [f if i != middle else f[1:] for i, f in enumerate(faces)]
    flipped = [f if i != middle else np.vstack([f[:1, ::-1], f[1:]]) for i, f in enumerate(faces)]
    assert not check(holed) and not trimesh.Trimesh(whole.vertices, np.concatenate(holed), process=False).is_watertight
    assert not check(flipped)
    assert not trimesh.Trimesh(whole.vertices, np.concatenate(flipped), process=False).is_winding_consistent
    store.remove()


def test_a_checkpoint_resumes_at_any_pair_to_the_same_pieces(tmp_path, samples):
    """Pieces saved up to pair 12, a temporary file and a damaged piece 13 left behind (a kill mid-write):
    the store reopened resumes after 12, and going on from its seam gives the uninterrupted pieces."""
    for sub in ("a", "b"):
        (tmp_path / sub).mkdir()
    reference = filled_store(tmp_path / "a", samples)
    out = tmp_path / "b" / "m.stl"
    store = SlabStore.open(out, SETTINGS, GRID.counts[2] - 1)
    for k, v, f in mesh_slabs.pieces(lambda n: samples[:, :, n], GRID, LEVEL):
        if k > 13:
            break
        store.save(k, v, f)
    path = store.folder / "00013-f.npy"
    path.write_bytes(path.read_bytes()[:-7])
    (store.folder / "00014-v.npy.tmp").write_bytes(b"half")
    store.release()

    said = []
    store = SlabStore.open(out, SETTINGS, GRID.counts[2] - 1, say=said.append)
    assert store.done == 12 and said == [f"resuming {out} from its checkpoint {store.folder.name}: 12 of 26 slabs "
                                         "are done"]
    assert sorted(p.name for p in store.folder.iterdir())[-3:] == ["00012-v.npy", "lock", "mesh.json"]
    for k, v, f in mesh_slabs.pieces(lambda n: samples[:, :, n], GRID, LEVEL, store.done + 1, store.seam()):
        store.save(k, v, f)
    for k in range(1, GRID.counts[2]):
        for a, b in zip(store.load(k), reference.load(k)):
            assert a.dtype == b.dtype and np.array_equal(a, b)
    store.release()

    said.clear()
    SlabStore.open(out, {"field": "another"}, GRID.counts[2] - 1, say=said.append).remove()
    assert said == [f"removed {store.folder.name}, the checkpoint of an earlier mesh to m.stl with other settings "
                    "(26 of 26 slabs)"]
    assert list(out.parent.iterdir()) == []


def test_a_field_that_jumps_across_the_level_far_from_the_origin_still_joins():
    """At large grid coordinates float32 rounds a vertex close to a grid point onto it: where a field
    jumps across the level (as the DE does inside the set, where the escape count changes), two plane
    vertices on perpendicular edges of one grid point would share a position and the seam could not
    join. Samples are held within SPAN voxels of the level, so each vertex keeps its own position."""
    nx, ny, nz = 4096, 3, 4
    grid = mesh_slabs.Grid((0.0, 0.0, 0.0), 1.0, (nx, ny, nz))
    rng = np.random.default_rng(3)
    # a field far below the level, except single samples just above it, each with both x neighbours
    # far below: the vertices on its two x edges lie a hundred-thousandth of a voxel either side of it
    field = np.full((nx, ny, nz), -1000.0, np.float32)
    for x in range(3000, 4000, 10):
        field[x, 1, 1:3] = 0.5 + rng.uniform(0.0, 0.01, 2).astype(np.float32)
    field[0] = field[-1] = 10.0                     # something to close on the box's faces
    pieces = list(mesh_slabs.pieces(lambda k: field[:, :, k], grid, 0.49))
    vertices = np.concatenate([grid.piece_world(k, v) for k, v, _ in pieces])
    assert len(vertices) > 0
    assert len(np.unique(vertices, axis=0)) == len(vertices)     # joined, and no two vertices in one place


def test_marching_in_worker_processes_gives_the_same_pieces():
    """pieces(workers=2) marches the blocks in other processes and joins them in order: the same
    vertices and triangles, bit for bit, as marching them here, empty pairs included."""
    grid = mesh_slabs.Grid((-1.3, -1.3, -1.3), 2.6 / 47, (48, 48, 48))
    x = grid.origin[0] + grid.step * np.arange(48)
    field = np.sqrt(x[:, None, None] ** 2 + x[None, :, None] ** 2 + x[None, None, :] ** 2).astype(np.float32)
    field += 0.05 * np.sin(7 * x)[:, None, None].astype(np.float32)
    one = list(mesh_slabs.pieces(lambda k: field[:, :, k], grid, 0.9))
    two = list(mesh_slabs.pieces(lambda k: field[:, :, k], grid, 0.9, workers=2))
    assert any(len(v) == 0 for _, v, _ in one) and any(len(v) for _, v, _ in one)
    assert len(one) == len(two)
    for (k1, v1, f1), (k2, v2, f2) in zip(one, two):
        assert k1 == k2 and np.array_equal(v1, v2) and np.array_equal(f1, f2)


def test_an_export_marches_in_parallel_only_on_slabs_and_machines_worth_a_process():
    small = mesh_slabs.Grid((0.0, 0.0, 0.0), 1.0, (64, 64, 64))
    large = mesh_slabs.Grid((0.0, 0.0, 0.0), 1.0, (512, 512, 8))
    assert mesh_slabs.marching_workers(small, cpus=16) == 1
    assert mesh_slabs.marching_workers(large, cpus=16) == 16
    assert mesh_slabs.marching_workers(large, cpus=mesh_slabs.PARALLEL_CPUS - 1) == 1
    cpus = len(os.sched_getaffinity(0))
    assert mesh_slabs.marching_workers(large) == (cpus if cpus >= mesh_slabs.PARALLEL_CPUS else 1)
