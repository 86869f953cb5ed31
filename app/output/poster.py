"""Posters: an image larger than one tile, rendered tile by tile into tile-sized targets and streamed
to disk, so that neither the GPU nor the CPU ever holds the whole image, and checkpointed tile by
tile, so that a poster stopped at any moment (Ctrl-C, SIGTERM, kill -9, a crash) resumes with every
tile it had finished.

Each tile is the same part of the same image (`Renderer.render(scene, origin=...)`: the rays of the
whole image, the acceleration blocks of the whole image, since tile origins are multiples of the
block size), so a poster equals the untiled render pixel for pixel, and its PNG byte for byte.

The checkpoint (app/output/poster_checkpoint.py's `TileStore`) is a folder beside the output,
`.NAME.DIGEST.poster`, holding every finished tile: the next run of the same poster resumes from it. A
finished poster moves its file
into place and removes the folder: nothing is left behind. The checkpoint takes the raw size of the
finished tiles on disk (3 bytes a pixel for PNG, 24 for EXR), in the output's folder.

The file is written in the order of the tile grid, as the tiles arrive (`PosterWriter.add`, any
order: a tile that arrives early waits in the checkpoint, not in memory): PNG (a scanline format) a
row of tiles at a time by app/output/png.py's PngWriter, once the row is complete; EXR through
OpenImageIO's ImageOutput as a tiled EXR (random-Y line order, so OpenEXR keeps nothing back) with write_tiles,
one poster tile at a time, in file tiles of at most 128 x 128 pixels that divide the poster tile, so
that OpenEXR compresses the file tiles of one write in parallel on its "exr_threads". The memory of
the writer is one row of tiles for PNG and one tile for EXR, whatever the size of the poster.
Written in grid order, a resumed poster's file is byte for byte the file of an uninterrupted run.

A PNG is compressed as every PNG of the package (app/output/png.py, whose bytes do not depend on how
the rows are handed over), so that a poster's PNG is the untiled render's byte for byte.

OpenImageIO's TIFF writer is not a third format here: it reports a failed Exif directory unless told
to write none, and keeps no custom attribute (the scene); PNG by rows and EXR by tiles already hold
the memory to a row of tiles.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from app.errors import UserError
from app.model.look import describe_look
from app.model.params import Scene
from app.output.atomic import folder_of
from app.output.black_view import ViewCheck
from app.output.images import ImageError, image_format, image_spec
from app.output.png import PngWriter
from app.output.poster_checkpoint import TileStore, poster_settings, remove_path  # noqa: F401 (importable here)
from app.output.tasks import tile_grid, tile_pixels  # noqa: F401 (importable here)

#: EXR file tiles: the largest side up to this that divides the poster tile's
EXR_TILE_MAX = 128
#: ... unless that is below this (a poster tile of 3 x a prime): then the poster tile is the file tile
EXR_TILE_MIN = 16


def tile_size(tile: tuple[int, int], block: int) -> tuple[int, int]:
    """The tile rounded down to multiples of the block size (at least one block)."""
    return max(block, tile[0] // block * block), max(block, tile[1] // block * block)



def exr_tile(tile: tuple[int, int]) -> tuple[int, int]:
    """The EXR file's tile for poster tiles of `tile`: each side the largest divisor of the poster
    tile's side up to EXR_TILE_MAX (a poster tile is then a whole number of file tiles, as
    write_tiles needs), or the side itself where that divisor is below EXR_TILE_MIN."""
    def side(n: int) -> int:
        d = next(d for d in range(min(n, EXR_TILE_MAX), 0, -1) if n % d == 0)
        return d if d >= min(n, EXR_TILE_MIN) else n
    return side(tile[0]), side(tile[1])


@contextlib.contextmanager
def _quiet_stderr():
    """fd 2 to /dev/null for the block: OpenImageIO's writers' own libraries may print on stderr
    when an unfinished file is closed, which only an abandoned poster does."""
    sys.stderr.flush()
    saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


# -- the file --------------------------------------------------------------------------------------
class PosterWriter:
    """Streams a width x height image to `path`, tile by tile, in any order of tiles, through the
    checkpoint `store` (by default the one `poster_settings(scene, tile, format)` names, resumed if
    it is there: `resumed` tiles are in it already, and `done` says which)."""

    def __init__(self, path, scene: Scene, tile: tuple[int, int], attributes: dict | None = None,
                 store: TileStore | None = None):
        self.path = Path(path)
        self.fmt = image_format(self.path)
        self.width, self.height, self.tile = scene.width, scene.height, tile
        folder = folder_of(self.path)
        if not folder.is_dir():
            raise ImageError(f"cannot write {str(self.path)!r}: folder {str(folder)!r} does not exist")
        self.spec = image_spec(self.width, self.height, self.fmt)
        if self.fmt == "exr":
            self.spec.tile_width, self.spec.tile_height = exr_tile(tile)
            self.spec.attribute("openexr:lineOrder", "randomY")
        self.attributes = dict(attributes or {})
        for k, v in self.attributes.items():
            self.spec.attribute(k, v)
        self.store = store if store is not None else TileStore.open(self.path, poster_settings(scene, tile, self.fmt))
        self.rects = tile_grid(self.width, self.height, tile)
        self.columns = len(range(0, self.width, tile[0]))
        self.written = 0          # tiles of self.rects (in grid order) in the file so far
        self.out = None           # opened at the first write: a PngWriter or OpenImageIO's ImageOutput
        self._file = None         # the PNG's open file
        try:
            self._write_ready({})
        except BaseException:
            self.abort(keep_tiles=True)
            raise

    @property
    def done(self) -> set:
        return self.store.done

    @property
    def resumed(self) -> int:
        return self.store.resumed

    def add(self, rect, pixels: np.ndarray) -> None:
        """A finished tile: into the checkpoint, then into the file with every tile after it that is ready."""
        rect = tuple(rect)
        self.store.save(rect, pixels)
        self._write_ready({rect: pixels})

    def _write_ready(self, fresh: dict) -> None:
        """Write the tiles that are next in grid order and in the checkpoint (`fresh`: those in memory)."""
        step = self.columns if self.fmt == "png" else 1      # PNG: a whole row of tiles at a time
        while self.written < len(self.rects) and all(r in self.store.done
                                                     for r in self.rects[self.written:self.written + step]):
            group = self.rects[self.written:self.written + step]
            if self.out is None:
                self._open()
            if self.fmt == "png":          # the row of tiles, one tile read at a time
                y0, y1 = group[0][1], group[0][3]
                row = np.empty((y1 - y0, self.width, self.spec.nchannels), np.uint8)
                for r in group:
                    row[:, r[0]:r[2]] = fresh[r] if r in fresh else self.store.load(r)
                try:
                    self.out.write_rows(row)
                except OSError as e:
                    self.abort(keep_tiles=True)
                    raise ImageError(f"cannot write {str(self.path)!r}: {e.strerror or e}") from None
                ok = True
            else:
                x0, y0, x1, y1 = r = group[0]
                ok = self.out.write_tiles(x0, x1, y0, y1, 0, 1,
                                          np.ascontiguousarray(fresh[r] if r in fresh else self.store.load(r)))
            if not ok:
                self._fail()
            self.written += step

    def _open(self) -> None:
        tmp = str(self.store.partial)
        if self.fmt == "png":
            try:
                self._file = open(tmp, "wb")
                self.out = PngWriter(self._file, self.width, self.height, self.attributes)
            except OSError as e:
                self.abort(keep_tiles=True)
                raise ImageError(f"cannot write {str(self.path)!r}: {e.strerror or e}") from None
            return
        self.out = oiio.ImageOutput.create(tmp)
        if self.out is None or not self.out.open(tmp, self.spec):
            self._fail()

    def _fail(self):
        message = (self.out.geterror() if self.out is not None else "") or oiio.geterror()
        self.abort(keep_tiles=True)
        raise ImageError(f"cannot write {str(self.path)!r}: {message}")

    def close(self) -> Path:
        """Finish the file, move it into place and remove the checkpoint (every tile must have been added)."""
        if self.written < len(self.rects):
            missing = len(self.rects) - len(self.store.done)
            self.abort(keep_tiles=True)
            raise ImageError(f"cannot write {str(self.path)!r}: {missing} tiles are missing")
        if self.out is None:
            self._open()
        if self.fmt == "png":
            try:
                self.out.close()
                self._file.close()
            except OSError as e:
                self.abort(keep_tiles=True)
                raise ImageError(f"cannot write {str(self.path)!r}: {e.strerror or e}") from None
            self._file = None
        elif not self.out.close():
            self._fail()
        self.out = None
        try:
            os.chmod(self.store.partial, 0o644)
            os.replace(self.store.partial, self.path)
        except OSError as e:
            self.abort(keep_tiles=True)
            raise ImageError(f"cannot write {str(self.path)!r}: {e.strerror or e}") from None
        self.store.remove()
        return self.path

    def abort(self, keep_tiles: bool = False) -> None:
        """Stop: the unfinished file is closed and removed, the checkpoint kept for the next run
        (`keep_tiles`, where it holds any) or removed."""
        if self._file is not None:
            with contextlib.suppress(OSError):     # a full disk fails the close's flush again
                self._file.close()
            self._file = None
        elif self.out is not None:
            with _quiet_stderr(), contextlib.suppress(Exception):
                self.out.close()
        self.out = None
        remove_path(self.store.partial)
        if keep_tiles and self.store.done:
            self.store.release()
        else:
            self.store.remove()


def render_poster(renderer, scene: Scene, path, tile: tuple[int, int], attributes: dict | None = None,
                  progress=None, store: TileStore | None = None, check: ViewCheck | None = None) -> Path:
    """Render `scene` (its width x height is the whole image) tile by tile with `renderer` (resized to
    each tile) into `path`, resuming from the checkpoint (`store`, by default the scene's); progress()
    after each tile rendered; `check` counts the lit pixels of the tiles rendered. Interrupted or
    failed, the finished tiles stay in the checkpoint."""
    tile = tile_size(tile, scene.params.block)
    writer = PosterWriter(path, scene, tile, attributes, store)
    try:
        for rect in tile_grid(scene.width, scene.height, tile):
            if rect not in writer.done:
                writer.add(rect, tile_pixels(renderer, scene, rect, writer.fmt, check))
                if progress is not None:
                    progress()
    except BaseException:
        writer.abort(keep_tiles=True)
        raise
    return writer.close()


# -- the command -----------------------------------------------------------------------------------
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
    settings = poster_settings(scene, tile, image_format(out), getattr(args, "precision_used", "float"))
    check = ViewCheck(scene)
    previous_sigterm = signal.signal(signal.SIGTERM, _interrupt)   # a SIGTERM keeps the finished tiles
    try:
        store = TileStore.open(out, settings, say=lambda text: print(f"mandelbulb: note: {text}", file=sys.stderr))
        try:
            device, seconds = _render_tiles(args, scene, out, tile, rects, attributes, store, check)
        except BaseException as e:
            if not store.done:             # failed before the first tile (no GPU, say): nothing to keep
                store.remove()
            elif isinstance(e, KeyboardInterrupt):
                store.release()
                print(f"mandelbulb: note: {len(store.done)} of {len(rects)} tiles are kept in {store.folder}; the "
                      f"same command resumes from them", file=sys.stderr)
            raise
    finally:
        signal.signal(signal.SIGTERM, previous_sigterm)
    resumed = f", {store.resumed} of them from the checkpoint" if store.resumed else ""
    print(f"{'replaced' if existed else 'wrote'} {out} ({scene.width}x{scene.height} in {len(rects)} tiles of "
          f"{tile[0]}x{tile[1]}{resumed}, {scene.method}"
          f"{f' {scene.params.block}x{scene.params.block}' if scene.method == 'accel' else ''}, shadows "
          f"{'on' if scene.shadows else 'off'}{describe_look(scene.look)}, {seconds:.2f} s on {device})")
    warning = check.warning()        # only where this run rendered every tile (a resumed one saw only some)
    if warning:
        print(f"mandelbulb: warning: {warning}", file=sys.stderr)
    return 0


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _render_tiles(args, scene, out, tile, rects, attributes, store, check) -> tuple[str, float]:
    """The tiles into the file, in this process or over Ray, under one progress bar; (device, seconds)."""
    from app.progress import bar as progress_bar

    todo = [r for r in rects if r not in store.done]
    with progress_bar(len(rects), "poster", "tile", initial=len(rects) - len(todo),
                      disable=len(rects) == 1 or None) as bar:
        if args.ray is not None:
            from app.output.distributed import cluster, render_poster_tiles
            writer = PosterWriter(out, scene, tile, attributes, store)
            try:
                with cluster(args.ray):   # the cluster's start and shutdown are not part of the poster's time
                    started = time.perf_counter()
                    device = render_poster_tiles(scene, todo, writer, args.ray, gpu=args.gpu,
                                                 gpus_per_task=args.gpus_per_task, passes=args.passes,
                                                 progress=lambda _result: bar.update()) if todo else "?"
                    writer.close()
                    seconds = time.perf_counter() - started
            except BaseException:
                writer.abort(keep_tiles=True)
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
                render_poster(renderer, scene, out, tile, attributes, progress=lambda: bar.update(), store=store,
                              check=check)
                device = describe(ctx)
            finally:
                renderer.release()
                ctx.release()
            seconds = time.perf_counter() - started
    return device, seconds
