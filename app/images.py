"""Image output through OpenImageIO: PNG (8-bit RGB) and EXR (R, G, B, A, Z, steps), atomic writes.

A file is written under a temporary name in the destination folder and renamed over the target
only once complete, so an interrupted write never leaves a half-written image.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from .renderer import Frame

FORMATS = {".png": "png", ".exr": "exr"}


class ImageError(RuntimeError):
    """The image cannot be written or read; str() is one sentence for the user."""


def frame_to_imagebuf(frame: Frame, fmt: str) -> oiio.ImageBuf:
    h, w = frame.depth.shape
    if fmt == "png":
        # opaque: the background is part of the picture (the EXR keeps the coverage in A)
        rgb = np.clip(frame.color[..., :3] * 255.0 + 0.5, 0, 255).astype(np.uint8)
        buf = oiio.ImageBuf(oiio.ImageSpec(w, h, 3, oiio.UINT8))
        buf.set_pixels(oiio.ROI(0, w, 0, h), np.ascontiguousarray(rgb))
        return buf
    pixels = np.concatenate([frame.color, frame.depth[..., None], frame.steps[..., None]], axis=-1)
    spec = oiio.ImageSpec(w, h, 6, oiio.FLOAT)
    spec.channelnames = ("R", "G", "B", "A", "Z", "steps")
    spec.alpha_channel = 3
    spec.z_channel = 4
    spec.attribute("compression", "zip")
    buf = oiio.ImageBuf(spec)
    buf.set_pixels(oiio.ROI(0, w, 0, h), np.ascontiguousarray(pixels, dtype=np.float32))
    return buf


def image_format(path: Path) -> str:
    fmt = FORMATS.get(Path(path).suffix.lower())
    if fmt is None:
        raise ImageError(f"cannot tell the image format of {str(path)!r}: use a .png or .exr file name")
    return fmt


def write_frame(frame: Frame, path, extra_attributes: dict | None = None) -> Path:
    """Write atomically; returns the path. Raises ImageError with a one-line reason."""
    path = Path(path)
    fmt = image_format(path)
    buf = frame_to_imagebuf(frame, fmt)
    for k, v in (extra_attributes or {}).items():
        buf.specmod().attribute(k, v)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ImageError(f"cannot write {str(path)!r}: folder {str(folder)!r} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=folder)
        os.close(fd)
    except OSError as e:
        raise ImageError(f"cannot write {str(path)!r}: {e.strerror or e}")
    try:
        if not buf.write(tmp, fmt) or buf.has_error:
            raise ImageError(f"cannot write {str(path)!r}: {buf.geterror() or oiio.geterror()}")
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as e:
        raise ImageError(f"cannot write {str(path)!r}: {e.strerror or e}")
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def read_image(path) -> tuple[np.ndarray, tuple[str, ...]]:
    """(pixels (H, W, C) float32, channel names) of an image file."""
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
