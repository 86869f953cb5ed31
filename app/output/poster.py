"""Posters: an image larger than one tile, rendered tile by tile into tile-sized targets and streamed
to disk, so that neither the GPU nor the CPU ever holds the whole image.

Each tile is the same part of the same image (`Renderer.render(scene, origin=...)`: the rays of the
whole image, the acceleration blocks of the whole image, since tile origins are multiples of the
block size), so a poster equals the untiled render pixel for pixel, and its PNG byte for byte.
The file is written through OpenImageIO's ImageOutput under a temporary name and renamed into place
once complete: PNG (8-bit RGB) a band of tiles at a time with write_scanlines (PNG is a scanline
format, so a band is the least it can take), EXR (R, G, B, A, Z, steps) as a tiled EXR with
write_tiles, one tile at a time. Tiles may arrive in any order (`PosterWriter.add`); a band is
written once all its tiles are in.
"""

from __future__ import annotations

import signal
import time
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from app.errors import UserError
from app.model.look import describe_look
from app.output.atomic import AtomicFile
from app.output.tasks import tile_pixels
from app.output.images import ImageError, image_format
from app.model.params import Scene


def tile_size(tile: tuple[int, int], block: int) -> tuple[int, int]:
    """The tile rounded down to multiples of the block size (at least one block)."""
    return max(block, tile[0] // block * block), max(block, tile[1] // block * block)


def tile_grid(width: int, height: int, tile: tuple[int, int]) -> list[tuple[int, int, int, int]]:
    """(x0, y0, x1, y1) of every tile, row by row from the top."""
    tw, th = tile
    return [(x0, y0, min(x0 + tw, width), min(y0 + th, height))
            for y0 in range(0, height, th) for x0 in range(0, width, tw)]


class PosterWriter:
    """Streams a width x height image to `path`, tile by tile, in any order of tiles."""

    def __init__(self, path, scene: Scene, tile: tuple[int, int], attributes: dict | None = None):
        self.path = Path(path)
        self.fmt = image_format(self.path)
        self.width, self.height, self.tile = scene.width, scene.height, tile
        folder = self.path.parent if str(self.path.parent) else Path(".")
        if not folder.is_dir():
            raise ImageError(f"cannot write {str(self.path)!r}: folder {str(folder)!r} does not exist")
        # the spec of app/output/images.py's frame_to_imagebuf, so that the files agree
        if self.fmt == "png":
            spec = oiio.ImageSpec(self.width, self.height, 3, oiio.UINT8)
        else:
            spec = oiio.ImageSpec(self.width, self.height, 6, oiio.FLOAT)
            spec.channelnames = ("R", "G", "B", "A", "Z", "steps")
            spec.alpha_channel = 3
            spec.z_channel = 4
            spec.attribute("compression", "zip")
            spec.tile_width, spec.tile_height = tile
        for k, v in (attributes or {}).items():
            spec.attribute(k, v)
        try:
            self.file = AtomicFile(self.path, prefix=f".{self.path.stem}.")
        except OSError as e:
            raise ImageError(f"cannot write {str(self.path)!r}: {e.strerror or e}")
        self.tmp = self.file.tmp
        self.out = oiio.ImageOutput.create(self.tmp)
        if self.out is None or not self.out.open(self.tmp, spec):
            self._fail()
        self.rows = [y0 for y0 in range(0, self.height, tile[1])]
        self.columns = len(range(0, self.width, tile[0]))
        self.pending: dict[int, dict[int, np.ndarray]] = {}   # PNG: band y0 -> x0 -> pixels
        self.next_band = 0

    def _fail(self):
        message = (self.out.geterror() if self.out is not None else "") or oiio.geterror()
        self.abort()
        raise ImageError(f"cannot write {str(self.path)!r}: {message}")

    def add(self, rect, pixels: np.ndarray) -> None:
        x0, y0, x1, y1 = rect
        if self.fmt == "exr":
            if not self.out.write_tiles(x0, x1, y0, y1, 0, 1, np.ascontiguousarray(pixels)):
                self._fail()
            return
        self.pending.setdefault(y0, {})[x0] = pixels
        while self.next_band < len(self.rows) and len(self.pending.get(self.rows[self.next_band], ())) == self.columns:
            y = self.rows[self.next_band]
            tiles = self.pending.pop(y)
            band = np.concatenate([tiles[x] for x in sorted(tiles)], axis=1)
            if not self.out.write_scanlines(y, y + band.shape[0], 0, np.ascontiguousarray(band)):
                self._fail()
            self.next_band += 1

    def close(self) -> Path:
        """Finish the file and move it into place (every tile must have been added)."""
        if self.fmt == "png" and self.next_band != len(self.rows):
            self.abort()
            raise ImageError(f"cannot write {str(self.path)!r}: tiles are missing")
        ok = self.out.close()
        if ok:
            self.out = None
        else:
            self._fail()
        try:
            self.file.commit()
        except OSError as e:
            self.abort()
            raise ImageError(f"cannot write {str(self.path)!r}: {e.strerror or e}")
        return self.path

    def abort(self) -> None:
        if self.out is not None:
            try:
                self.out.close()
            except Exception:
                pass
            self.out = None
        self.file.discard()


def render_poster(renderer, scene: Scene, path, tile: tuple[int, int], attributes: dict | None = None,
                  progress=None) -> Path:
    """Render `scene` (its width x height is the whole image) tile by tile with `renderer` (resized to
    each tile) into `path`; progress() after each tile."""
    tile = tile_size(tile, scene.params.block)
    writer = PosterWriter(path, scene, tile, attributes)
    try:
        for rect in tile_grid(scene.width, scene.height, tile):
            writer.add(rect, tile_pixels(renderer, scene, rect, writer.fmt))
            if progress is not None:
                progress()
    except BaseException:
        writer.abort()
        raise
    return writer.close()


def poster_command(args, scene: Scene, out: Path, tile: tuple[int, int]) -> int:
    """`mandelbulb render` of an image larger than one tile (or with --ray): tiles in this process or
    over a Ray cluster, one progress bar, then the same report line as a plain render."""
    if args.ray is not None:
        if getattr(args, "precision_used", "float") != "float":
            raise UserError("--ray renders in float32 only; render this deep zoom without --ray")
        from app.output.distributed import require_ray
        require_ray()
    tile = tile_size(tile, scene.params.block)
    rects = tile_grid(scene.width, scene.height, tile)
    attributes = {"mandelbulb:scene": scene.to_json()}
    existed = out.exists()
    previous_sigterm = signal.signal(signal.SIGTERM, _interrupt)   # a SIGTERM removes the partial file
    try:
        device, seconds = _render_tiles(args, scene, out, tile, rects, attributes)
    finally:
        signal.signal(signal.SIGTERM, previous_sigterm)
    print(f"{'replaced' if existed else 'wrote'} {out} ({scene.width}x{scene.height} in {len(rects)} tiles of "
          f"{tile[0]}x{tile[1]}, {scene.method}"
          f"{f' {scene.params.block}x{scene.params.block}' if scene.method == 'accel' else ''}, shadows "
          f"{'on' if scene.shadows else 'off'}{describe_look(scene.look)}, {seconds:.2f} s on {device})")
    return 0


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _render_tiles(args, scene, out, tile, rects, attributes) -> tuple[str, float]:
    """The tiles into the file, in this process or over Ray, under one progress bar; (device, seconds)."""
    from app.progress import bar as progress_bar

    with progress_bar(len(rects), "poster", "tile", disable=len(rects) == 1 or None) as bar:
        if args.ray is not None:
            from app.output.distributed import cluster, render_poster_tiles
            writer = PosterWriter(out, scene, tile, attributes)
            try:
                with cluster(args.ray):   # the cluster's start and shutdown are not part of the poster's time
                    started = time.perf_counter()
                    device = render_poster_tiles(scene, rects, writer, args.ray, gpu=args.gpu,
                                                 gpus_per_task=args.gpus_per_task, passes=args.passes,
                                                 progress=lambda _result: bar.update())
                    writer.close()
                    seconds = time.perf_counter() - started
            except BaseException:
                writer.abort()
                raise
        else:
            from app.gpu.context import describe, headless_context
            from app.gpu.pass_choice import resolve
            from app.gpu.renderer import Renderer

            started = time.perf_counter()
            ctx = headless_context(args.gpu)
            renderer = Renderer(ctx, *tile, passes=resolve(ctx, args.passes),
                                precision=getattr(args, "precision_used", "float"))
            try:
                render_poster(renderer, scene, out, tile, attributes, progress=lambda: bar.update())
                device = describe(ctx)
            finally:
                renderer.release()
                ctx.release()
            seconds = time.perf_counter() - started
    return device, seconds
