"""Image output: PNG (8-bit RGB, app/output/png.py) and EXR (R, G, B, A, Z, steps, through OpenImageIO),
atomic writes.

A file is written under a temporary name in the destination folder and renamed over the target
only once complete, so an interrupted write never leaves a half-written image. `check_output` tells
before any rendering whether the file can be written at all.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from app.model.params import short_repr
from app.gpu.frame import Frame
from app.output.atomic import AtomicFile, atomic_path, folder_of
from app.output.png import write_png_file

if TYPE_CHECKING:
    import OpenImageIO as oiio

FORMATS = {".png": "png", ".exr": "exr"}
#: OpenImageIO (EXRs, reading, ImageBufs) is imported where it is first used: a PNG frame's writer
#: process and `animate`'s start need none of it
#: the EXR's compression: lossless zip of 16 scanlines (or one tile) per chunk; OpenEXR compresses the
#: chunks of one write on OpenImageIO's "exr_threads" (every core by default). An empty DateTime keeps
#: OpenImageIO from writing the current time: the same image is the same bytes (a resumed poster too)
EXR_ATTRIBUTES = {"compression": "zip", "DateTime": ""}
EXR_CHANNELS = ("R", "G", "B", "A", "Z", "steps")


class ImageError(RuntimeError):
    """The image cannot be written or read; str() is one sentence for the user."""


def image_spec(width: int, height: int, fmt: str) -> oiio.ImageSpec:
    """The file's layout: PNG 8-bit RGB, EXR six float channels with the EXR's attributes."""
    import OpenImageIO as oiio

    if fmt == "png":
        return oiio.ImageSpec(width, height, 3, oiio.UINT8)
    spec = oiio.ImageSpec(width, height, len(EXR_CHANNELS), oiio.FLOAT)
    spec.channelnames = EXR_CHANNELS
    spec.alpha_channel = 3
    spec.z_channel = 4
    for k, v in EXR_ATTRIBUTES.items():
        spec.attribute(k, v)
    return spec


def file_pixels(frame: Frame, fmt: str) -> np.ndarray:
    """The frame's pixels as the file stores them: (h, w, 3) uint8 for PNG (opaque: the background is
    part of the picture; the EXR keeps the coverage in A), (h, w, 6) float32 for EXR."""
    if fmt == "png":
        return np.clip(frame.color[..., :3] * 255.0 + 0.5, 0, 255).astype(np.uint8)
    return np.ascontiguousarray(np.concatenate([frame.color, frame.depth[..., None], frame.steps[..., None]],
                                               axis=-1), dtype=np.float32)


def frame_to_imagebuf(frame: Frame, fmt: str) -> oiio.ImageBuf:
    import OpenImageIO as oiio

    h, w = frame.depth.shape
    buf = oiio.ImageBuf(image_spec(w, h, fmt))
    buf.set_pixels(oiio.ROI(0, w, 0, h), file_pixels(frame, fmt))
    return buf


def image_format(path: Path) -> str:
    fmt = FORMATS.get(Path(path).suffix.lower())
    if fmt is None:
        raise ImageError(f"cannot tell the image format of {short_repr(str(path))}: use a .png or .exr file name")
    return fmt


_folder = folder_of


def check_output(path) -> str:
    """Everything about writing the image `path` that is known before rendering: its format and
    `check_writable`. Returns the format; raises ImageError with a one-line reason."""
    fmt = image_format(Path(path))
    check_writable(path)
    return fmt


def check_writable(path) -> None:
    """That a file can be written at `path`, before any work is done for it: the name fits the file
    system, the folder exists (where a file stands in its way, that file is named) and takes a new file
    (one is created there and removed again), the path is no folder. Raises ImageError with a one-line reason."""
    path = Path(path)
    shown, folder = short_repr(str(path)), _folder(path)
    try:
        try:
            name_max = os.pathconf(folder if folder.is_dir() else ".", "PC_NAME_MAX")
        except (OSError, ValueError):
            name_max = 255
        if len(os.fsencode(path.name)) > name_max:
            raise ImageError(f"cannot write {shown}: its name is {len(os.fsencode(path.name))} bytes long, "
                             f"the file system allows at most {name_max}")
        if not folder.is_dir():
            # the nearest part of the path that is there: a file in the way (out.png/x.png where out.png
            # is a file) or a link to nothing is named, rather than the folder said not to exist
            blocker = next((f for f in (folder, *folder.parents) if os.path.lexists(f)), None)
            if blocker is not None and not blocker.is_dir():
                what = "a link to nothing" if not blocker.exists() else "a file, not a folder"
                raise ImageError(f"cannot write {shown}: {short_repr(str(blocker))} is {what}")
            raise ImageError(f"cannot write {shown}: folder {short_repr(str(folder))} does not exist")
        if path.is_dir():
            raise ImageError(f"cannot write {shown}: it is a folder")
        AtomicFile(path).discard()      # the folder takes a new file
    except OSError as e:
        raise ImageError(f"cannot write {shown}: {e.strerror or e}") from None
    except ValueError as e:          # a NUL character in the path
        raise ImageError(f"cannot write {shown}: {e}") from None


def write_frame(frame: Frame, path, extra_attributes: dict | None = None, temp_prefix: str | None = None) -> Path:
    """Write atomically (under atomic_path's hidden temporary name, or `temp_prefix`'s); returns the
    path. Raises ImageError with a one-line reason. Whether the file can be written at all is
    check_output's question, asked by the callers before they render."""
    path = Path(path)
    fmt = image_format(path)
    if fmt == "png":
        return write_png(file_pixels(frame, fmt), path, extra_attributes, temp_prefix)
    return write_imagebuf(frame_to_imagebuf(frame, fmt), path, extra_attributes, temp_prefix)


def write_png(pixels: np.ndarray, path, attributes: dict | None = None, temp_prefix: str | None = None) -> Path:
    """(H, W, 3) uint8 `pixels` with text `attributes` into the PNG `path` (app/output/png.py), under a
    hidden temporary name (atomic_path's, or `temp_prefix`) renamed into place once complete: every
    PNG the package writes of a whole image. Raises ImageError with a one-line reason."""
    path = Path(path)
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] != 3:
        raise ValueError(f"pixels of shape {pixels.shape} and type {pixels.dtype} are no 8-bit RGB image")
    try:
        with atomic_path(path, **({"prefix": temp_prefix} if temp_prefix else {})) as tmp:
            write_png_file(pixels, tmp, attributes)
    except OSError as e:
        raise ImageError(f"cannot write {short_repr(str(path))}: {e.strerror or e}") from None
    return path


def write_imagebuf(buf, path, attributes: dict | None = None, temp_prefix: str | None = None) -> Path:
    """`buf` with `attributes` into the image file `path` through OpenImageIO (the EXRs), under a hidden temporary name (atomic_path's,
    or `temp_prefix`) renamed into place once complete. Raises ImageError with a one-line reason."""
    import OpenImageIO as oiio

    path = Path(path)
    fmt = image_format(path)
    for k, v in (attributes or {}).items():
        buf.specmod().attribute(k, v)
    shown = short_repr(str(path))
    try:
        with atomic_path(path, **({"prefix": temp_prefix} if temp_prefix else {})) as tmp:
            if not buf.write(tmp, fmt) or buf.has_error:
                raise ImageError(f"cannot write {shown}: {buf.geterror() or oiio.geterror()}")
    except OSError as e:
        raise ImageError(f"cannot write {shown}: {e.strerror or e}") from None
    return path


def read_image(path) -> tuple[np.ndarray, tuple[str, ...]]:
    """(pixels (H, W, C) float32, channel names) of an image file."""
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(path))
    if buf.has_error:
        raise ImageError(f"cannot read {str(path)!r}: {buf.geterror()}")
    return buf.get_pixels(oiio.FLOAT), tuple(buf.spec().channelnames)


def unique_path(folder: Path, stem: str, suffixes: tuple[str, ...]) -> str:
    """A stem `stem-NNN` for which no `folder/stem-NNN{suffix}` exists yet (nothing is overwritten)."""
    n = 1
    while any((folder / f"{stem}-{n:03d}{s}").exists() for s in suffixes):
        n += 1
    return f"{stem}-{n:03d}"
