"""Posters (app/output/poster.py): an image rendered tile by tile into tile-sized targets equals the untiled
render, its PNG byte for byte, for both methods and block sizes, and the file streams out through
OpenImageIO without a whole-image array."""

import os

import numpy as np
import OpenImageIO as oiio
import pytest

from app.cli import main
from app.output.images import read_image, write_frame
from app.output.poster import PosterWriter, render_poster, tile_grid, tile_size
from app.gpu.renderer import Renderer
from conftest import small_scene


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


def test_a_sigterm_leaves_no_partial_poster(tmp_path):
    """A poster stopped by SIGTERM (e.g. `timeout`) removes its temporary file: nothing half-written."""
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    out = tmp_path / "big.png"
    proc = subprocess.Popen([sys.executable, "-m", "app", "render", "--width", "1500", "--height", "1500",
                             "--tile", "150x150", "--out", str(out)], cwd=root, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": str(root)})
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".big.*")) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)   # the temporary file appears when the first tile is written
    time.sleep(0.3)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip().endswith("mandelbulb: interrupted"), err
    assert list(tmp_path.iterdir()) == []
