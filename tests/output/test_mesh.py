"""app/output/mesh.py (`mandelbulb mesh`): the exported surface is closed and consistently oriented, lies on
the float64 DE's level set, looks from the front camera like the ray-marched image of that level set, works
for the Mandelbox through the same path, bad input is one line with nothing written, and a killed export
resumes to the same file."""

import contextlib
import dataclasses
import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh
from helpers import ROOT

from app.cli import main
from app.gpu.renderer import Renderer
from app.model.camera import basis
from app.model.params import load_scene
from app.output import mesh, mesh_slabs
from app.reference import mandelbox

#: the grid of the CI tests: small enough for llvmpipe, fine enough for the front view's silhouette
N = 64


def extract(slabs, grid, level):
    """Vertices (world units) and triangles of the level set of the field that `slabs(k)` gives plane by
    plane, all of mesh.pieces in memory (what an export streams piece by piece)."""
    verts, faces = [np.zeros((0, 3))], [np.zeros((0, 3), np.int64)]
    for k, v, f in mesh.pieces(slabs, grid, level):
        verts.append(grid.piece_world(k, v))
        faces.append(f.astype(np.int64))
    return np.concatenate(verts), np.concatenate(faces)


def sample_mesh(ctx, scene, grid, level):
    """The trimesh.Trimesh of the scene's fractal on `grid` at `level`, its DE sampled on the GPU."""
    from app.gpu.slab_sampler import SlabSampler

    with SlabSampler(ctx, scene, grid.origin, grid.step, grid.counts[0], grid.counts[1]) as sampler:
        v, f = extract(sampler.slab, grid, level)
    return trimesh.Trimesh(v, f, process=False)



@pytest.fixture(scope="module")
def front(gl_context):
    scene = load_scene("front")
    grid = mesh.make_grid(scene, N)
    level = mesh.level_per_voxel(scene) * grid.step
    return scene, grid, level, sample_mesh(gl_context, scene, grid, level)


def test_the_stitched_pairs_are_marching_cubes_on_the_whole_grid():
    """A field with a saddle and two blobs, extracted pair of planes by pair, gives the vertices and
    triangles scikit-image gives on the whole array at once: the seams add and lose nothing."""
    from skimage.measure import marching_cubes

    grid = mesh.Grid((-1.0, -1.0, -1.0), 2.0 / 30, (31, 29, 27))
    i, j, k = np.meshgrid(*(np.arange(n) for n in grid.counts), indexing="ij")
    p = grid.world(np.stack([i, j, k], axis=-1))
    field = np.minimum(np.linalg.norm(p - (0.3, 0, 0), axis=-1), np.linalg.norm(p + (0.3, 0.1, 0), axis=-1)) - 0.4
    field = (field + 0.1 * np.sin(7 * p[..., 2])).astype("f4")
    level = 0.05
    v, f = extract(lambda n: field[:, :, n], grid, level)
    prepared = np.stack([mesh_slabs.prepare(field[:, :, n], level, grid.step, n in (0, grid.counts[2] - 1))
                         for n in range(grid.counts[2])], axis=2)
    wv, wf, _, _ = marching_cubes(prepared, level, method="lewiner", gradient_direction="descent")
    assert len(v) == len(wv) and len(f) == len(wf)
    def rows(a):
        a = np.round(a, 4)
        return a[np.lexsort(a.T[::-1])]
    assert np.allclose(rows((v - np.asarray(grid.origin)) / grid.step), rows(wv.astype("f8")), atol=2e-4)
    stitched = trimesh.Trimesh(v, f, process=False)
    assert stitched.is_watertight and stitched.volume > 0


def test_the_bulb_is_watertight_oriented_and_without_degenerate_triangles(front):
    *_, m = front
    assert len(m.faces) > 10000
    assert m.is_watertight and m.is_winding_consistent
    assert m.volume > 0                                 # normals point out of the solid
    assert m.area_faces.min() > 0
    assert len(np.unique(m.vertices, axis=0)) == len(m.vertices)     # the seams left no duplicate


def test_every_vertex_lies_on_a_grid_edge_where_the_float64_de_crosses_the_level(front):
    """Rule: a vertex lies on one grid edge (one voxel long); the float64 DE minus the level has opposite
    signs at that edge's ends (up to the NUDGE the sampler moves samples by), so the level set passes
    within one voxel of it."""
    scene, grid, level, m = front
    g = (m.vertices - np.asarray(grid.origin)) / grid.step
    frac = g - np.round(g)
    axis = np.abs(frac).argmax(axis=1)
    assert np.all(np.sort(np.abs(frac), axis=1)[:, :2] < 1e-9)          # two coordinates on the grid
    a, b = np.round(g), np.round(g)
    rows = np.arange(len(g))
    a[rows, axis], b[rows, axis] = np.floor(g[rows, axis]), np.ceil(g[rows, axis])
    p = scene.params
    da = mesh.bulb.de(grid.world(a), p.power, p.iterations, p.bailout) - level
    db = mesh.bulb.de(grid.world(b), p.power, p.iterations, p.bailout) - level
    slack = 2 * mesh.NUDGE * grid.step
    assert np.all(np.minimum(da, db) < slack) and np.all(np.maximum(da, db) > -slack)
    dv = mesh.bulb.de(m.vertices, p.power, p.iterations, p.bailout) - level
    assert np.median(np.abs(dv)) < 0.05 * grid.step


def rasterise(m, camera, width, height) -> np.ndarray:
    """The pixels (rows from the top) whose centres some triangle covers, projected with
    app/model/camera.py's convention."""
    f, r, u = basis(camera.eye, camera.target, camera.up)
    d = m.vertices - np.asarray(camera.eye)
    z, t = d @ f, np.tan(np.radians(camera.fov) / 2)
    x = ((d @ r) / z / (width / height * t) + 1) * width / 2 - 0.5
    y = (1 - (d @ u) / z / t) * height / 2 - 0.5
    tri = np.stack([x, y], axis=-1)[m.faces]
    mask = np.zeros((height, width), bool)
    lo, hi = np.floor(tri.min(axis=1)).astype(int), np.ceil(tri.max(axis=1)).astype(int)
    size = int((hi - lo).max()) + 1
    for start in range(0, len(tri), 4096):
        T, L = tri[start:start + 4096], lo[start:start + 4096]
        oy, ox = np.mgrid[0:size, 0:size]
        X, Y = L[:, 0, None, None] + ox, L[:, 1, None, None] + oy

        def edge(p, q):
            return ((q[:, 0] - p[:, 0])[:, None, None] * (Y - p[:, 1, None, None])
                    - (q[:, 1] - p[:, 1])[:, None, None] * (X - p[:, 0, None, None]))
        e = [edge(T[:, 0], T[:, 1]), edge(T[:, 1], T[:, 2]), edge(T[:, 2], T[:, 0])]
        inside = ((e[0] >= 0) & (e[1] >= 0) & (e[2] >= 0)) | ((e[0] <= 0) & (e[1] <= 0) & (e[2] <= 0))
        inside &= (X >= 0) & (X < width) & (Y >= 0) & (Y < height)
        mask[Y[inside], X[inside]] = True
    return mask


def test_the_silhouette_from_the_front_camera_is_the_ray_marched_hit_mask(ctx, front):
    """The renderer at 256 x 256 drawing the mesh's level set: its hit test DE < alpha t with alpha = level / t
    at the eye's distance from the centre (t varies by the bulb's radius over the image, so the two differ
    at the edges)."""
    scene, grid, level, m = front
    size = 256
    alpha = level / float(np.linalg.norm(scene.camera.eye))
    view = dataclasses.replace(scene, width=size, height=size, params=dataclasses.replace(scene.params, alpha=alpha))
    renderer = Renderer(ctx, size, size)
    try:
        renderer.render(view)
        hit = np.isfinite(renderer.read().depth)
    finally:
        renderer.release()
    drawn = rasterise(m, scene.camera, size, size)
    assert 0.2 < hit.mean() < 0.8
    assert (drawn == hit).mean() >= 0.98


def test_a_box_through_the_bulb_is_closed_on_its_faces(ctx):
    scene = load_scene("front")
    grid = mesh.make_grid(scene, 48, mesh.parse_box("-1.3,-1.3,0,1.3,1.3,1.3"))
    level = mesh.level_per_voxel(scene) * grid.step
    m = sample_mesh(ctx, scene, grid, level)
    assert m.is_watertight and m.volume > 0
    # cut on the box's face z = 0: a cap within the first voxel layer (between its clamped samples and the next)
    assert 0 <= m.bounds[0, 2] < grid.step
    assert (m.vertices[:, 2] < grid.step).sum() > 200


def test_the_mandelbox_goes_through_the_same_path(ctx):
    scene = load_scene("box")
    grid = mesh.make_grid(scene, 48)
    m = sample_mesh(ctx, scene, grid, mesh.level_per_voxel(scene) * grid.step)
    assert len(m.faces) > 5000 and m.is_watertight and m.is_winding_consistent and m.volume > 0
    assert m.bounds[1].max() < grid.origin[0] * -1 - grid.step      # inside the box: not closed by its faces


def test_outside_the_cube_the_mandelbox_de_is_at_least_the_stated_ratio_of_the_distance(rng):
    p = rng.uniform(-9.0, 9.0, (200_000, 3))
    beyond = np.abs(p).max(axis=1) - mandelbox.CUBE_HALF_SIDE
    p, beyond = p[beyond > 0.01], beyond[beyond > 0.01]
    for iterations in (10, 20):
        assert np.all(mandelbox.de(p, iterations) >= mesh.MANDELBOX_OUTSIDE_RATIO * beyond)


def test_largest_keeps_the_part_with_most_triangles(front):
    *_, m = front
    dust = trimesh.creation.icosphere(subdivisions=1, radius=0.01)
    dust.apply_translation((3.0, 0.0, 0.0))
    both = trimesh.util.concatenate([dust, m])
    assert len(both.split(only_watertight=False)) == 2
    big = mesh.largest_part(both)
    assert len(big.faces) == len(m.faces) and big.is_watertight and big.bounds[1, 0] < 2.0


def test_decimation_keeps_the_budget_the_closure_and_the_volume(front):
    *_, m = front
    small = mesh.decimate(m, 5000)
    assert 4000 < len(small.faces) <= 5000
    assert small.is_watertight and small.is_winding_consistent
    assert small.volume == pytest.approx(m.volume, rel=0.02)


# -- the command ------------------------------------------------------------------------------------
def run(argv):
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = main(argv)
    return code, out.getvalue(), err.getvalue().splitlines()


@pytest.mark.parametrize("suffix", [".stl", ".ply", ".glb", ".obj"])
def test_the_command_writes_each_format(tmp_path, suffix):
    out = tmp_path / f"bulb{suffix}"
    code, text, _ = run(["mesh", "--resolution", "40", "--out", str(out)])
    assert code == 0 and text.startswith(f"wrote {out}") and "watertight" in text
    loaded = trimesh.load(out, force="mesh")
    assert len(loaded.faces) == int(text.split(" triangles")[0].split()[-1])
    assert sorted(os.listdir(tmp_path)) == [out.name]       # no temporary file left


def test_ply_and_glb_carry_the_orbit_trap_colours_unless_no_colour(tmp_path):
    for suffix in (".ply", ".glb"):
        out = tmp_path / f"bulb{suffix}"
        code, text, _ = run(["mesh", "--resolution", "40", "--out", str(out)])
        assert code == 0 and "coloured" in text
        colours = trimesh.load(out, force="mesh").visual.vertex_colors
        assert len(np.unique(colours[:, :3], axis=0)) > 50
    out = tmp_path / "plain.ply"
    code, text, _ = run(["mesh", "--resolution", "40", "--out", str(out), "--no-colour"])
    assert code == 0 and "coloured" not in text
    assert len(np.unique(trimesh.load(out).visual.vertex_colors, axis=0)) == 1      # trimesh's default grey


def test_an_existing_file_is_refused_unless_replace(tmp_path):
    out = tmp_path / "bulb.stl"
    out.write_text("old")
    code, _, lines = run(["mesh", "--resolution", "40", "--out", str(out)])
    assert code == 2 and lines == [f"mandelbulb: error: {str(out)!r} exists; use --replace to replace it"]
    assert out.read_text() == "old"
    code, text, _ = run(["mesh", "--resolution", "40", "--out", str(out), "--replace", "--largest", "--max-triangles",
                         "2000"])
    assert code == 0 and text.startswith("replaced") and 1000 < len(trimesh.load(out).faces) <= 2000


@pytest.mark.parametrize("extra, needle", [
    (["--out", "x.step"], "--out takes a mesh file"),
    (["--out", "nowhere/x.stl"], "does not exist"),
    (["--out", "x.stl", "--box", "1,2,3"], "six numbers"),
    (["--out", "x.stl", "--box", "0,0,0,1,-1,1"], "y0 < y1"),
    (["--out", "x.stl", "--resolution", "5"], "--resolution must be in"),
    (["--out", "x.stl", "--resolution", "12"], "too coarse"),
    (["--out", "x.stl", "--power", "nan"], "power"),
    (["--out", "x.stl", "--scene", "no-such-scene"], "no-such-scene"),
    (["--out", "x.stl", "--box", "5,5,5,6,6,6"], "no surface"),
    (["--out", "x.stl", "--colour"], "holds no vertex colours"),
    (["--out", "x.stl", "--max-triangles", "2"], "at least 4"),
])
def test_bad_input_is_one_line(tmp_path, monkeypatch, extra, needle):
    monkeypatch.chdir(tmp_path)
    code, _, lines = run(["mesh", "--resolution", "32", *extra])
    assert code == 2 and len(lines) == 1 and lines[0].startswith("mandelbulb: error: "), lines
    assert needle in lines[0]
    assert os.listdir(tmp_path) == []


# -- kills and checkpoints --------------------------------------------------------------------------
#: 191 slab pairs, coloured and streamed: about 2 s on llvmpipe, time to stop it part-way
SLOW = ["mesh", "--resolution", "192"]


def pieces_in_checkpoint(folder: Path) -> int:
    return sum(1 for c in folder.glob(".*.mesh") for _ in c.glob("*-f.npy"))


def test_a_killed_export_resumes_to_the_same_bytes_and_leaves_nothing(tmp_path):
    """kill -9 once part of the slabs are checkpointed: the next run says it resumes, samples only the slabs
    after the last finished one, and its file is byte for byte an uninterrupted run's; then nothing but the
    file is left (no checkpoint, no partial file)."""
    out = tmp_path / "run" / "bulb.ply"
    out.parent.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "app", *SLOW, "--out", str(out)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    deadline = time.monotonic() + 120
    while pieces_in_checkpoint(out.parent) < 60 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    proc.kill()
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    kept = pieces_in_checkpoint(out.parent)
    assert 60 <= kept < 191 and not out.exists()
    code, text, err = run([*SLOW, "--out", str(out)])
    assert code == 0 and f": {kept} of 191 slabs are done" in err[0]
    assert f"{kept} of 191 slabs from the checkpoint" in text
    assert sorted(p.name for p in out.parent.iterdir()) == [out.name]
    reference = tmp_path / "bulb.ply"
    assert run([*SLOW, "--out", str(reference)])[0] == 0
    assert out.read_bytes() == reference.read_bytes()


def test_the_docs_view_draws_the_mesh_lit_and_in_its_colours(tmp_path, ctx):
    """A red sphere's PLY through `python -m app.output.mesh_view`: the corners are the background, the
    disc in the middle is red and lit from the viewer's side (brighter than its darkest part, never black
    in the middle), about the sphere's share of the picture."""
    from app.output import mesh_view
    from app.output.images import read_image

    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    sphere.visual.vertex_colors = np.tile([200, 30, 20, 255], (len(sphere.vertices), 1)).astype(np.uint8)
    sphere.export(tmp_path / "sphere.ply")
    assert mesh_view.main([str(tmp_path / "sphere.ply"), str(tmp_path / "sphere.png"), "--size", "96"]) == 0
    pixels, _ = read_image(tmp_path / "sphere.png")
    pixels = 255 * np.asarray(pixels, np.float64)                 # read_image gives 0..1
    background = np.round(255 * mesh_view._linear_to_srgb(np.asarray(mesh_view.BACKGROUND)))
    assert np.allclose(pixels[0, 0, :3], background, atol=1) and np.allclose(pixels[-1, -1, :3], background, atol=1)
    drawn = np.abs(pixels[..., :3] - background).max(axis=-1) > 3
    assert 0.1 < drawn.mean() < 0.5
    red, green = pixels[..., 0][drawn], pixels[..., 1][drawn]
    assert np.all(red >= green) and pixels[48, 48, 0] > 150 and red.max() > red.min() + 60
