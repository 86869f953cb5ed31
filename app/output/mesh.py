"""`mandelbulb mesh`: the fractal's surface as a triangle mesh (.stl, .ply, .glb, .obj), for 3D printing.

The DE is sampled on the GPU on an N^3 grid over the set's bounding box (or --box), one z-slab at a time
(app/gpu/slab_sampler.py); scikit-image's marching cubes extracts the level set DE = level (docs/rendering/
mesh.md derives it) from each pair of adjacent slabs, stitched exactly on their shared plane, and each pair's
piece goes into a checkpoint beside the output as it is finished (app/output/mesh_slabs.py), so that a
stopped export resumes. The file is then written from the pieces (app/output/mesh_files.py): STL and PLY
streamed piece by piece, in memory that does not grow with the surface; GLB and OBJ, and --largest and
--max-triangles, through the whole mesh in trimesh. Vertex colours come from the orbit trap, for PLY and GLB.
The file is written inside the checkpoint and renamed into place once complete; then the checkpoint goes.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from app.errors import UserError
from app.flags import flag_name
from app.model.camera import pixel_angle
from app.model.parameters import PARAMETERS
from app.model.params import RenderParams, Scene, builtin_scenes, load_scene
from app.output.images import check_writable
from app.output.mesh_files import EdgeCheck, Pieces, encode_colours, whole_mesh, write_ply, write_stl
from app.output.mesh_slabs import CHECKPOINT_LAYOUT, NUDGE, Grid, SlabStore, marching_workers, pieces  # noqa: F401 (importable here)
from app.reference import de as bulb
from app.reference import mandelbox

#: the files trimesh writes for us, by suffix
MESH_SUFFIXES = (".stl", ".ply", ".glb", ".obj")
#: the files that carry vertex colours (and get them by default): PLY as sRGB bytes, what viewers show;
#: glTF's COLOR_0 is linear by its specification
COLOUR_SUFFIXES = (".ply", ".glb")
#: the grid's points per side
RESOLUTION_RANGE = (8, 4096)
#: the files written piece by piece from the checkpoint (app/output/mesh_files.py), unless a whole-mesh
#: step (--largest, --max-triangles) is asked for
STREAMED_SUFFIXES = (".stl", ".ply")


#: fast-simplification's aggression (0..10): its default 7 left a non-manifold edge decimating the 128^3 front
#: mesh to 50 000 triangles, 5 kept it watertight down to 8 000 (and 4 and 3 too; 3 stopped short at 10 472)
DECIMATION_AGGRESSION = 5


def level_per_voxel(scene: Scene) -> float:
    """c in level = c x voxel: the renderer's hit threshold alpha t at the distance t where one pixel of
    the scene's camera spans one voxel (t pixel_angle = voxel), i.e. alpha / pixel_angle."""
    return scene.params.alpha / float(pixel_angle(scene.camera.fov, scene.height))


#: outside the cube |p|_max <= 6 that holds the Mandelbox the DE is at least this times |p|_max - 6: measured
#: 0.17 at 10 to 40 iterations over 400 000 random points out to 9 (tests/output/test_mesh.py checks it);
#: below 10 iterations the DE is no lower bound there and the box's faces close the surface instead
MANDELBOX_OUTSIDE_RATIO = 0.15


def bounding_half_side(scene: Scene, resolution: int) -> float:
    """Half the side a of a cube about the origin whose outermost samples all lie outside the level set.

    Outside a ball or cube B holding the set the DE is at least q times the distance d beyond S, B's radius
    or half side: the Mandelbulb's ball |p| > 1.05 R with q = 0.4 of |p| - R (app/reference/de.py's
    HIT_BOUND_RATIO), the Mandelbox's cube |p|_max > 6 with q = MANDELBOX_OUTSIDE_RATIO. So DE < c h only
    within max(B, S + c h / q), and one voxel more keeps the cube's faces outside: with h = 2 a / (N - 1),
    a = max(S / (1 - k), B / (1 - 2 / (N - 1))), k = 2 (c / q + 1) / (N - 1)."""
    c = level_per_voxel(scene)
    if scene.fractal == "mandelbox":
        size = bound = mandelbox.CUBE_HALF_SIDE
        q = MANDELBOX_OUTSIDE_RATIO
    else:
        size = bulb.radii(scene.params.power, scene.params.bailout)["uBoundRadius"]
        bound, q = size * bulb.BOUND_MARGIN, bulb.HIT_BOUND_RATIO
    k = 2.0 * (c / q + 1.0) / (resolution - 1)
    if k >= 0.5:
        raise UserError(f"--resolution {resolution} is too coarse for this scene's level ({c:.2f} voxels): "
                        f"give at least {math.ceil(4.0 * (c / q + 1.0)) + 2}")
    return max(size / (1.0 - k), bound / (1.0 - 2.0 / (resolution - 1)))


def make_grid(scene: Scene, resolution: int, box=None) -> Grid:
    """Cubic voxels, `resolution` samples along the box's longest side."""
    if box is None:
        a = bounding_half_side(scene, resolution)
        lo, hi = np.full(3, -a), np.full(3, a)
    else:
        lo, hi = np.asarray(box[:3], float), np.asarray(box[3:], float)
    step = float((hi - lo).max()) / (resolution - 1)
    counts = tuple(int(max(2, math.ceil((hi[i] - lo[i]) / step - 1e-9) + 1)) for i in range(3))
    return Grid(tuple(float(x) for x in lo), step, counts)


def mesh_settings(scene: Scene, grid: Grid, level: float) -> dict:
    """Everything an export's pieces depend on: its checkpoint resumes only the same."""
    return {"layout": CHECKPOINT_LAYOUT, "scene": json.loads(scene.to_json()),
            "grid": {"origin": list(grid.origin), "step": grid.step, "counts": list(grid.counts)}, "level": level}


def extract_into(ctx, scene: Scene, grid: Grid, level: float, store: SlabStore, progress=None) -> None:
    """The pieces after the store's last into it, sampled on the GPU; progress() after each."""
    from app.gpu.slab_sampler import SlabSampler

    if store.done == store.pairs:
        return
    with SlabSampler(ctx, scene, grid.origin, grid.step, grid.counts[0], grid.counts[1]) as sampler:
        for k, v, f in pieces(sampler.slab, grid, level, store.done + 1, store.seam(), marching_workers(grid)):
            store.save(k, v, f)
            if progress:
                progress()


def vertex_colours(albedo, vertices: np.ndarray, normals: np.ndarray, level: float, suffix: str) -> np.ndarray:
    """RGBA bytes (n, 4) of the artist look's orbit-trap albedo (`albedo`: app/gpu/slab_sampler.py
    AlbedoSampler) beneath each vertex: at the vertex moved inwards along its normal by the level, near the
    set's own surface that the renderer colours (on the shell itself, a level of several voxels away, the
    orbits escape at once and give one colour). sRGB-encoded for PLY, linear for glTF (COLOUR_SUFFIXES)."""
    return encode_colours(albedo(vertices - level * normals), suffix)


def decimate(mesh, max_triangles: int):
    """At most `max_triangles` triangles, by quadric error decimation (trimesh's, through the
    fast-simplification package), at DECIMATION_AGGRESSION."""
    return mesh.simplify_quadric_decimation(face_count=max_triangles, aggression=DECIMATION_AGGRESSION)


def largest_part(mesh):
    """The connected part with the most triangles (face adjacency through shared edges)."""
    parts = mesh.split(only_watertight=False)
    return max(parts, key=lambda m: len(m.faces)) if len(parts) else mesh


# -- command --------------------------------------------------------------------------------------
def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scene", default="front",
                   help=f"built-in scene ({', '.join(builtin_scenes())}) or path to a .json scene file: its fractal, "
                        "parameters, and the camera whose pixel sets the level (docs/rendering/mesh.md)")
    p.add_argument("--resolution", type=int, default=256,
                   help=f"grid points along the box's longest side ({RESOLUTION_RANGE[0]}..{RESOLUTION_RANGE[1]}, "
                        "default 256)")
    p.add_argument("--out", required=True, help=f"the mesh file: {', '.join(MESH_SUFFIXES)}")
    p.add_argument("--box", metavar="X0,Y0,Z0,X1,Y1,Z1",
                   help="the part of space to mesh (default: a cube holding the whole set); the surface is "
                        "closed on the box's faces (write --box=-1,... when it starts with a minus)")
    p.add_argument("--largest", action="store_true", help="keep only the largest connected part (drops the dust)")
    p.add_argument("--max-triangles", type=int, metavar="K",
                   help="decimate to at most K triangles (quadric error, trimesh with fast-simplification; "
                        "a budget far below the grid's count may leave the mesh not watertight, which is said)")
    p.add_argument("--replace", action="store_true", help="replace an existing --out")
    p.add_argument("--colour", action=argparse.BooleanOptionalAction, default=None,
                   help="vertex colours from the orbit trap, as the artist look colours the surface (PLY and GLB "
                        "only; default: on for them)")
    for spec in PARAMETERS.values():
        if spec.name in ("power", "iterations", "bailout", "alpha"):
            p.add_argument(flag_name(spec.name), dest=spec.name, metavar=spec.kind.__name__.upper(),
                           help=f"{spec.meaning} [{spec.low}..{spec.high}, default: the scene's]")
    p.add_argument("--gpu", type=int, default=0, help="EGL device index of the GPU to sample on")


def parse_box(text: str):
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 6 or not all(math.isfinite(x) for x in values):
        raise UserError(f"--box must be six numbers x0,y0,z0,x1,y1,z1, got {text!r}")
    if not all(values[i] < values[i + 3] for i in range(3)):
        raise UserError(f"--box must have x0 < x1, y0 < y1 and z0 < z1, got {text!r}")
    return values


def scene_of(args) -> Scene:
    scene = load_scene(args.scene)
    params = {f: getattr(scene.params, f) for f in RenderParams.__dataclass_fields__}
    for name in ("power", "iterations", "bailout", "alpha"):
        value = getattr(args, name, None)
        if value is not None:
            params[name] = PARAMETERS[name].check(value)
    return dataclasses.replace(scene, params=RenderParams(**params))


def check_out(out: Path, replace: bool) -> None:
    if out.suffix.lower() not in MESH_SUFFIXES:
        raise UserError(f"cannot write {str(out)!r}: --out takes a mesh file ({', '.join(MESH_SUFFIXES)})")
    if out.exists() and not out.is_dir() and not replace:
        raise UserError(f"{str(out)!r} exists; use --replace to replace it")
    check_writable(out)          # the folder, a file in its way, a folder at the name: as images say it


def run(args) -> int:
    out = Path(args.out)
    check_out(out, args.replace)
    lo, hi = RESOLUTION_RANGE
    if not lo <= args.resolution <= hi:
        raise UserError(f"--resolution must be in [{lo}, {hi}], got {args.resolution}")
    box = parse_box(args.box) if args.box is not None else None
    suffix = out.suffix.lower()
    if args.colour and suffix not in COLOUR_SUFFIXES:
        raise UserError(f"a {suffix} file holds no vertex colours: --colour needs {' or '.join(COLOUR_SUFFIXES)}")
    colour = suffix in COLOUR_SUFFIXES if args.colour is None else args.colour
    if args.max_triangles is not None and args.max_triangles < 4:
        raise UserError(f"--max-triangles must be at least 4, got {args.max_triangles}")
    scene = scene_of(args)
    try:
        import skimage  # noqa: F401  (checked before the GPU starts)
        import trimesh  # noqa: F401
        if args.max_triangles is not None:
            import fast_simplification  # noqa: F401
    except ImportError:
        raise UserError("mesh export needs scikit-image and trimesh, --max-triangles fast-simplification too: "
                        "pip install -e '.[mesh]'") from None
    grid = make_grid(scene, args.resolution, box)
    level = level_per_voxel(scene) * grid.step

    from app.gpu.context import describe, headless_context

    ctx = headless_context(args.gpu)
    started = time.perf_counter()
    previous_sigterm = signal.signal(signal.SIGTERM, _interrupt)   # a SIGTERM keeps the finished slabs
    try:
        store = SlabStore.open(out, mesh_settings(scene, grid, level), grid.counts[2] - 1, say=_note)
        try:
            resumed = store.done
            _extract(ctx, scene, grid, level, store)
            stats = _write(ctx, scene, args, grid, level, store, suffix, colour)
            os.chmod(store.partial(suffix), 0o644)
            existed = out.exists()
            os.replace(store.partial(suffix), out)
        except BaseException as e:
            if isinstance(e, UserError) or not store.done:     # nothing worth resuming
                store.remove()
            else:
                store.release()
                if isinstance(e, KeyboardInterrupt):
                    _note(f"{store.done} of {store.pairs} slabs are kept in {store.folder}; the same command "
                          "resumes from them")
            raise
    finally:
        signal.signal(signal.SIGTERM, previous_sigterm)
    store.remove()
    seconds = time.perf_counter() - started
    nx, ny, nz = grid.counts
    vertices, triangles, watertight = stats
    from_checkpoint = f", {resumed} of {store.pairs} slabs from the checkpoint" if resumed else ""
    print(f"{'replaced' if existed else 'wrote'} {out} ({vertices} vertices, {triangles} triangles, "
          f"{'watertight' if watertight else 'not watertight'}{', coloured' if colour else ''}; "
          f"{nx}x{ny}x{nz} grid of {grid.step:.4g}, level {level:.4g}{from_checkpoint}; {seconds:.2f} s on "
          f"{describe(ctx)})")
    return 0


def _note(text: str) -> None:
    print(f"mandelbulb: note: {text}", file=sys.stderr)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _extract(ctx, scene: Scene, grid: Grid, level: float, store: SlabStore) -> None:
    """The missing pieces into the store, with a progress bar over the slab pairs."""
    from app.progress import bar

    progress = bar(store.pairs, "mesh", "slab", initial=store.done, disable=not sys.stderr.isatty())
    try:
        extract_into(ctx, scene, grid, level, store, lambda: progress.update(1))
    finally:
        progress.close()


def _write(ctx, scene: Scene, args, grid: Grid, level: float, store: SlabStore, suffix: str, colour: bool):
    """The file from the store's pieces, into store.partial(suffix): streamed where no whole-mesh step is
    asked for, else through the whole mesh; (vertices, triangles, watertight)."""
    from app.gpu.slab_sampler import AlbedoSampler
    from app.progress import bar

    streamed = suffix in STREAMED_SUFFIXES and not args.largest and args.max_triangles is None
    reads = store.done * (2 if suffix == ".ply" and streamed else 1)     # PLY reads the pieces twice
    progress = bar(reads, "write", "slab", disable=not sys.stderr.isatty())
    parts = Pieces(store, grid, lambda: progress.update(1))
    if parts.triangles == 0:
        progress.close()
        raise UserError("the box holds no surface: nothing to write (try the default box)")
    path = store.partial(suffix)
    albedo = AlbedoSampler(ctx, scene) if colour else None
    try:
        if streamed:
            edges = EdgeCheck()
            if suffix == ".stl":
                write_stl(path, parts, edges)
            else:
                write_ply(path, parts, (lambda v, n: vertex_colours(albedo, v, n, level, suffix)) if colour else None,
                          edges)
            return parts.vertices, parts.triangles, edges.watertight
        mesh = whole_mesh(parts)
        progress.close()
        if args.largest:
            mesh = largest_part(mesh)
        if args.max_triangles is not None and len(mesh.faces) > args.max_triangles:
            mesh = decimate(mesh, args.max_triangles)
            if not mesh.is_watertight:
                print(f"mandelbulb: warning: decimated to {len(mesh.faces)} triangles the mesh is not watertight: a "
                      "larger --max-triangles (or a smaller --resolution) keeps it closed", file=sys.stderr)
        if colour:
            mesh.visual.vertex_colors = vertex_colours(albedo, mesh.vertices, mesh.vertex_normals, level, suffix)
        mesh.export(path, file_type=suffix[1:])
        return len(mesh.vertices), len(mesh.faces), mesh.is_watertight
    finally:
        progress.close()
        if albedo is not None:
            albedo.release()
