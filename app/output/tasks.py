"""One unit of a render's work, shared by the local loops (app/output/animate.py, poster.py) and the Ray
workers (app/output/distributed.py): a flight's frame into its file, a poster's tile into pixels."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.gpu.antialias import render_image
from app.model.params import Scene
from app.output.frame_writer import write_frame_file
from app.output.images import file_pixels


def frame_attributes(scene: Scene) -> dict:
    """Metadata of a frame file: the scene it shows, as `mandelbulb render` writes it."""
    return {"mandelbulb:scene": scene.to_json()}


def render_frame(renderer, scene: Scene, out: Path) -> bool:
    """Render one frame to `out` unless it is there already (a finished frame, e.g. of an earlier
    attempt of the same task); returns whether it rendered. The file appears complete or not at all,
    the same file as a flight in one process writes."""
    if out.exists():
        return False
    write_frame_file(render_image(renderer, scene), out, frame_attributes(scene))   # the look's samples
    return True


def frame_rgb8(renderer, scene: Scene) -> np.ndarray:
    """Render one frame and return its (H, W, 3) uint8 RGB, the pixels of its PNG (a video's frame)."""
    return file_pixels(render_image(renderer, scene), "png")


def tile_pixels(renderer, scene: Scene, rect, fmt: str, check=None) -> np.ndarray:
    """Render one tile and return its pixels as the file stores them: (h, w, 3) uint8 for PNG,
    (h, w, 6) float32 for EXR, converted exactly as app/output/images.py converts a whole frame.
    `check` (app/output/black_view.py's ViewCheck) counts the tile's lit pixels."""
    x0, y0, x1, y1 = rect
    renderer.resize(x1 - x0, y1 - y0)
    frame = render_image(renderer, scene, origin=(x0, y0))   # the look's samples
    if check is not None:
        check.add(frame, origin=(x0, y0))
    return file_pixels(frame, fmt)


def tile_grid(width: int, height: int, tile: tuple[int, int]) -> list[tuple[int, int, int, int]]:
    """(x0, y0, x1, y1) of every tile, row by row from the top."""
    tw, th = tile
    return [(x0, y0, min(x0 + tw, width), min(y0 + th, height))
            for y0 in range(0, height, th) for x0 in range(0, width, tw)]
