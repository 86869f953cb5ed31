"""A poster's checkpoint: a folder beside the output, `.NAME.DIGEST.poster`, that keeps every finished tile
so that a stopped poster resumes with them (app/output/poster.py writes the file).

DIGEST is a hash of everything the file's bytes depend on (`poster_settings`: the scene with its size and
look, the tile, the format, the precision). Each finished tile is written there as a raw .npy file under a
temporary name and renamed, so a tile file is complete or absent; the folder also holds the output file
while it is written. The folder itself, its lock, its manifest and the removal of a checkpoint of the same
output with other settings are app/output/checkpoint.py's.
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

import numpy as np

from app.model.params import Scene
from app.output.checkpoint import LOCK, Kind, Store, open_checkpoint, remove_path
from app.output.images import image_spec
from app.output.tasks import tile_grid

#: the layout of a checkpoint folder (part of its digest: a new layout never resumes an old one)
CHECKPOINT_LAYOUT = 1
CHECKPOINT_SUFFIX = ".poster"
MANIFEST = "poster.json"
POSTER = Kind(CHECKPOINT_SUFFIX, MANIFEST, "poster", "rendering this poster", "tiles", "*.npy")


def poster_settings(scene: Scene, tile: tuple[int, int], fmt: str, precision: str = "float") -> dict:
    """Everything a poster's tiles and file depend on: its checkpoint resumes only the same."""
    return {"layout": CHECKPOINT_LAYOUT, "scene": json.loads(scene.to_json()), "tile": list(tile), "format": fmt,
            "precision": precision}


# -- the checkpoint --------------------------------------------------------------------------------
class TileStore(Store):
    """A poster's checkpoint folder: its finished tiles (`done`, `save`, `load`), the partial output
    file (`partial`) and its lock. `open` finds, resumes or removes earlier ones."""

    def __init__(self, folder: Path, lock_fd: int, rects, fmt: str, done: set):
        self.folder, self._lock, self.fmt = folder, lock_fd, fmt
        self.rects = {(r[0], r[1]): tuple(r) for r in rects}
        self.done = done
        self.resumed = len(done)
        self.partial = folder / f"partial.{fmt}"

    @classmethod
    def open(cls, out, settings: dict, say=None) -> "TileStore":
        """The checkpoint of `out` for `settings`: resumed where one is left (say() tells how many tiles
        it holds), else new; a left-over checkpoint of `out` with other settings is removed (say()
        names it). Raises UserError when another process holds this one."""
        out = Path(out)
        say = say or (lambda text: None)
        scene = settings["scene"]
        rects = tile_grid(scene["width"], scene["height"], tuple(settings["tile"]))
        folder, lock_fd, kept = open_checkpoint(POSTER, out, settings, len(rects), CHECKPOINT_LAYOUT, say)
        store = cls(folder, lock_fd, rects, settings["format"], set())
        if kept:
            store._find_tiles()
            if store.done:
                say(f"resuming {out} from its checkpoint {folder.name}: {len(store.done)} of {len(rects)} tiles "
                    f"are done")
        return store

    def _find_tiles(self) -> None:
        """The tile files that are complete and of the right shape; anything else of an earlier run
        (temporary files, the partial output) is removed."""
        pixel = image_spec(1, 1, self.fmt)
        dtype, channels = (np.uint8 if self.fmt == "png" else np.float32), pixel.nchannels
        for path in self.folder.iterdir():
            if path.name in (MANIFEST, LOCK):
                continue
            rect = self._rect_of(path.name)
            if rect is not None:
                x0, y0, x1, y1 = rect
                with contextlib.suppress(Exception), open(path, "rb") as f:
                    read_header = {(1, 0): np.lib.format.read_array_header_1_0,
                                   (2, 0): np.lib.format.read_array_header_2_0}[np.lib.format.read_magic(f)]
                    shape, fortran, kind = read_header(f)
                    if shape == (y1 - y0, x1 - x0, channels) and kind == np.dtype(dtype) and not fortran and \
                            path.stat().st_size == f.tell() + int(np.prod(shape)) * kind.itemsize:
                        self.done.add(rect)
                        continue
            remove_path(path)
        self.resumed = len(self.done)

    def _rect_of(self, name: str):
        stem, _, ext = name.partition(".")
        x0, _, y0 = stem.partition("-")
        if ext != "npy" or not (x0.isdigit() and y0.isdigit()):
            return None
        return self.rects.get((int(x0), int(y0)))

    def _tile_path(self, rect) -> Path:
        return self.folder / f"{rect[0]}-{rect[1]}.npy"

    def save(self, rect, pixels: np.ndarray) -> None:
        """The tile into the checkpoint, complete or absent."""
        self.save_array(self._tile_path(rect), pixels)
        self.done.add(tuple(rect))

    def load(self, rect) -> np.ndarray:
        return np.load(self._tile_path(rect), allow_pickle=False)
