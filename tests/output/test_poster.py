"""Posters (app/output/poster.py): an image rendered tile by tile into tile-sized targets equals the untiled
render, its PNG byte for byte, for both methods and block sizes, and the file streams out through
OpenImageIO without a whole-image array."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from app.cli import commands as cli
from app.cli import main
from app.output.images import read_image, write_frame
from app.output.poster import PosterWriter, TileStore, exr_tile, poster_settings, render_poster, tile_grid, tile_size
from app.gpu.renderer import Renderer
from helpers import ROOT, small_scene


@pytest.mark.parametrize("method,block", [("accel", 3), ("accel", 5), ("classic", 3)])
def test_a_tiled_poster_equals_the_untiled_render(ctx, tmp_path, method, block):
    """90 x 60 in 30 x 30 tiles (3 x 2, and edge blocks of 5 that straddle no tile): the PNG files are
    identical bytes, the EXR's six channels identical values (a tiled EXR is laid out differently)."""
    scene = small_scene("front", size=(90, 60), method=method, block=block)
    attrs = {"mandelbulb:scene": scene.to_json()}
    whole = Renderer(ctx, 90, 60)
    try:
        whole.render(scene)
        frame = whole.read()
    finally:
        whole.release()
    write_frame(frame, tmp_path / "whole.png", attrs)
    write_frame(frame, tmp_path / "whole.exr", attrs)
    tiles = Renderer(ctx, 30, 30)
    try:
        for ext in ("png", "exr"):
            render_poster(tiles, scene, tmp_path / f"tiled.{ext}", (30, 30), attrs)
        assert (tiles.width, tiles.height) == (30, 30)         # never larger than one tile
    finally:
        tiles.release()
    assert (tmp_path / "tiled.png").read_bytes() == (tmp_path / "whole.png").read_bytes()
    a, ch_a = read_image(tmp_path / "whole.exr")
    b, ch_b = read_image(tmp_path / "tiled.exr")
    assert ch_a == ch_b == ("R", "G", "B", "A", "Z", "steps") and np.array_equal(a, b)
    assert oiio.ImageInput.open(str(tmp_path / "tiled.exr")).spec().tile_width == 30
    assert 0.1 < frame.hit.mean() < 0.9
    assert not list(tmp_path.glob(".*"))


def test_edge_tiles_and_odd_sizes(ctx, tmp_path):
    """A 67 x 41 poster in 30 x 30 tiles: edge tiles of 7 and 11 pixels, the same image as untiled."""
    scene = small_scene("cave", size=(67, 41))
    assert tile_grid(67, 41, (30, 30))[-1] == (60, 30, 67, 41)
    assert tile_size((32, 31), 3) == (30, 30) and tile_size((2, 2), 5) == (5, 5)
    tiles = Renderer(ctx, 30, 30)
    whole = Renderer(ctx, 67, 41)
    try:
        render_poster(tiles, scene, tmp_path / "t.png", (30, 30))
        whole.render(scene)
        write_frame(whole.read(), tmp_path / "w.png")
    finally:
        tiles.release()
        whole.release()
    assert (tmp_path / "t.png").read_bytes() == (tmp_path / "w.png").read_bytes()


def test_tiles_in_any_order_and_an_aborted_poster_leaves_nothing(ctx, tmp_path):
    scene = small_scene("front", size=(60, 60))
    rects = tile_grid(60, 60, (30, 30))
    r = Renderer(ctx, 30, 30)
    try:
        from app.output.tasks import tile_pixels
        pixels = {rect: tile_pixels(r, scene, rect, "png") for rect in rects}
    finally:
        r.release()
    writer = PosterWriter(tmp_path / "p.png", scene, (30, 30))
    for rect in reversed(rects):
        writer.add(rect, pixels[rect])
    writer.close()
    ordered = PosterWriter(tmp_path / "q.png", scene, (30, 30))
    for rect in rects:
        ordered.add(rect, pixels[rect])
    ordered.close()
    assert (tmp_path / "p.png").read_bytes() == (tmp_path / "q.png").read_bytes()
    broken = PosterWriter(tmp_path / "b.png", scene, (30, 30))
    broken.add(rects[0], pixels[rects[0]])
    broken.abort()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.png", "q.png"]


def test_render_command_makes_a_poster_beyond_one_tile(tmp_path, capsys):
    base = ["render", "--scene", "broccolis", "--width", "100", "--height", "70"]
    assert main([*base, "--out", str(tmp_path / "whole.png")]) == 0
    assert main([*base, "--tile", "45x30", "--out", str(tmp_path / "poster.png")]) == 0
    out = capsys.readouterr().out
    assert "(100x70 in 9 tiles of 45x30, accel 3x3" in out
    assert (tmp_path / "whole.png").read_bytes() == (tmp_path / "poster.png").read_bytes()
    for bad, needle in (("45", "--tile must be WIDTHxHEIGHT"), ("0x10", "--tile sides must be in [1, 16384]")):
        assert main([*base, "--tile", bad, "--out", str(tmp_path / "x.png")]) == 2
        assert needle in capsys.readouterr().err


# -- crashes and checkpoints ------------------------------------------------------------------------
#: 16 tiles of 60 x 60 at 16 samples: about 0.2 s a tile on llvmpipe, time to stop it half-way
SLOW = ["render", "--width", "240", "--height", "240", "--tile", "60x60", "--samples", "16"]


def start_poster(out: Path, *extra) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "app", *SLOW, *extra, "--out", str(out)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})


def tiles_in_checkpoint(folder: Path) -> list[Path]:
    return [p for c in folder.glob(".*.poster") for p in c.glob("*.npy")]


def wait_for_tiles(proc, folder: Path, count: int) -> int:
    """Poll until the checkpoint holds `count` tiles (or the run ended); how many it holds."""
    deadline = time.monotonic() + 120
    while len(tiles_in_checkpoint(folder)) < count and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    return len(tiles_in_checkpoint(folder))


def uninterrupted(tmp_path: Path, name: str, capsys) -> bytes:
    """The same poster rendered in one go (in this process), in a folder of its own."""
    folder = tmp_path / "reference"
    folder.mkdir(exist_ok=True)
    assert main([*SLOW, "--out", str(folder / name)]) == 0
    capsys.readouterr()
    return (folder / name).read_bytes()


@pytest.mark.parametrize("fmt", ["png", "exr"])
def test_a_killed_poster_resumes_to_the_same_bytes(tmp_path, capsys, fmt):
    """kill -9 once the first tiles are checkpointed: the next run says it resumes, renders only the
    tiles that were missing, and its file is byte for byte an uninterrupted run's; then nothing but the
    file is left (no checkpoint, no partial file)."""
    out = tmp_path / "run" / f"p.{fmt}"
    out.parent.mkdir()
    proc = start_poster(out)
    kept = wait_for_tiles(proc, out.parent, 2)
    proc.kill()
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert 2 <= kept < 16 and not out.exists()
    kept = len(tiles_in_checkpoint(out.parent))          # a tile may have landed since
    assert main([*SLOW, "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert f": {kept} of 16 tiles are done" in captured.err
    assert f"in 16 tiles of 60x60, {kept} of them from the checkpoint" in captured.out
    assert out.read_bytes() == uninterrupted(tmp_path, out.name, capsys)
    assert sorted(p.name for p in out.parent.iterdir()) == [out.name]


def test_a_sigterm_keeps_the_finished_tiles_and_no_partial_file(tmp_path, capsys):
    """A poster stopped by SIGTERM (e.g. `timeout`) after its first row of tiles went into the PNG:
    exit 130, no libpng noise, a note that says where the tiles are; the folder holds the checkpoint
    (its tiles, manifest, lock) and no partial file; the next run resumes from it."""
    out = tmp_path / "big.png"
    proc = start_poster(out)
    assert wait_for_tiles(proc, tmp_path, 6) >= 6         # the first row of 4 is in the PNG
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip().endswith("mandelbulb: interrupted"), err
    assert "libpng" not in err and "tiles are kept in" in err and "the same command resumes" in err
    [checkpoint] = [p for p in tmp_path.iterdir()]
    names = {p.name for p in checkpoint.iterdir()}
    assert checkpoint.name.startswith(".big.png.") and checkpoint.name.endswith(".poster")
    assert {"poster.json", "lock"} <= names and not any(n.startswith("partial") or n.endswith(".tmp") for n in names)
    assert main([*SLOW, "--out", str(out)]) == 0
    assert "resuming" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.png"]
    assert out.read_bytes() == uninterrupted(tmp_path, out.name, capsys)


def test_a_checkpoint_of_other_settings_is_removed_with_a_message(tmp_path, capsys):
    """A left-over checkpoint of the same output with another size (a killed run of another poster):
    removed, in one line that names it; a checkpoint of another output in the folder is not touched."""
    small = ["render", "--width", "60", "--height", "60", "--tile", "30x30", "--look", "thesis"]
    scene = small_scene("front", size=(90, 60))
    for name in ("p.png", "other.png"):
        store = TileStore.open(tmp_path / name, poster_settings(scene, (30, 30), "png"))
        store.save((0, 0, 30, 30), np.zeros((30, 30, 3), np.uint8))
        store.release()
    [old] = [p.name for p in tmp_path.glob(".p.png.*.poster")]
    assert main([*small, "--out", str(tmp_path / "p.png")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err == [f"mandelbulb: note: removed {old}, the checkpoint of an earlier poster to p.png with other "
                   f"settings (1 of 6 tiles)"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [next(p.name for p in tmp_path.glob(".other.png.*")), "p.png"]


def test_a_checkpoint_in_use_is_refused_and_a_damaged_tile_rendered_again(tmp_path, capsys):
    """A second run of the poster while the first holds its checkpoint: one line, exit 2, nothing
    touched. A tile file cut short (a disk error) is not taken: it is rendered again."""
    argv = ["render", "--width", "60", "--height", "60", "--tile", "30x30", "--look", "thesis",
            "--out", str(tmp_path / "p.png")]
    assert main(argv) == 0
    whole = (tmp_path / "p.png").read_bytes()
    scene = cli.scene_from_args(cli.build_parser(argv).parse_args(argv))
    settings = poster_settings(scene, (30, 30), "png")
    store = TileStore.open(tmp_path / "p.png", settings)
    capsys.readouterr()
    assert main(argv) == 2
    assert "another mandelbulb is rendering this poster" in capsys.readouterr().err
    store.save((0, 0, 30, 30), np.zeros((30, 30, 3), np.uint8))    # a wrong tile, then cut short
    path = store.folder / "0-0.npy"
    path.write_bytes(path.read_bytes()[:-1])
    store.save((30, 0, 60, 30), np.asarray(read_image(tmp_path / "p.png")[0][:30, 30:60] * 255 + 0.5, np.uint8))
    store.release()
    assert main(argv) == 0
    assert "1 of 4 tiles are done" in capsys.readouterr().err
    assert (tmp_path / "p.png").read_bytes() == whole


@pytest.mark.parametrize("fmt", ["png", "exr"])
def test_the_writer_holds_a_row_of_tiles_not_the_image(ctx, tmp_path, fmt):
    """Peak memory (tracemalloc: every numpy array) of a poster 5x as tall grows by less than a third of
    a tile's file pixels per extra tile (the bookkeeping of tiles: their rectangles, the set of finished
    ones, the renderer's timings), so no tile is held, and stays below what the writer may hold, a row of
    tiles for PNG (3 bytes a pixel) or one tile for EXR (24 bytes), plus a few of a tile's frames (24 bytes
    a pixel) for the rendering and that bookkeeping: the tiles that wait for their row are on disk."""
    import tracemalloc

    tile, width, bpp = (63, 63), 384, 3 if fmt == "png" else 24
    per_tile = tile[0] * tile[1] * 3 // 3       # a third of a PNG tile's pixels, a 24th of an EXR tile's
    r = Renderer(ctx, 63, 63)
    peaks, tiles = {}, {}
    try:
        render_poster(r, small_scene("front", size=(63, 63)), tmp_path / f"warm.{fmt}", tile)   # programs compiled
        for height in (189, 945):
            scene = small_scene("front", size=(width, height))
            tracemalloc.start()
            render_poster(r, scene, tmp_path / f"{height}.{fmt}", tile)
            peaks[height] = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            tiles[height] = len(tile_grid(width, height, tile))
    finally:
        r.release()
    assert peaks[945] - peaks[189] < per_tile * (tiles[945] - tiles[189]), peaks
    writer = (width if fmt == "png" else tile[0]) * tile[1] * bpp
    assert peaks[945] < writer + 4 * tile[0] * tile[1] * 24 + per_tile * tiles[945], peaks
