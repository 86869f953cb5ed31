"""The package's PNG files: 8-bit RGB, the rows filtered with PNG's Sub filter (numpy) and deflated by
ISA-L (python-isal's zlib stream, level 2), written as a stream of rows.

ISA-L deflates a frame several times faster than zlib at the same size (docs/what-we-tried.md: a
1920 x 1080 frame in about a sixth of the CPU time of OpenImageIO's libpng at zlib level 1, which
spent a third of it copying the pixels into an ImageBuf). Rows reach the compressor in bands of BAND
rows, whatever the sizes of the pieces the caller hands over, and each piece of compressed data the
compressor gives back is one IDAT chunk, written as it comes (ISA-L keeps up to about a megabyte of
input before it gives any back): the same rows make the same chunks, so that an image written at once (`render`, a flight's frame) and the same
image written a row of tiles at a time (a poster) are the same bytes.

A file holds the chunks IHDR, sRGB with the gAMA and cHRM an sRGB file carries for readers that do not
know sRGB (the colour space OpenImageIO gives 8-bit PNGs, as before), a text chunk per attribute
(tEXt, or iTXt where the text is not Latin-1), the IDATs and IEND.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
from isal import isal_zlib

#: ISA-L's level (0-3): 2 is as fast as 1 on rendered frames and a little smaller; 3 is slower
LEVEL = 2
#: rows per call of the compressor
BAND = 16
SIGNATURE = b"\x89PNG\r\n\x1a\n"
_SUB = 1                   # PNG's filter type 1: each byte minus the byte a pixel (3 bytes) before it


def _chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", isal_zlib.crc32(body, isal_zlib.crc32(kind)))


def text_chunk(key: str, value: str) -> bytes:
    """A tEXt chunk of `key` and `value`, or an iTXt (its text UTF-8, uncompressed) where the value is not
    Latin-1. The key is 1 to 79 Latin-1 characters in both (PNG's keyword)."""
    try:
        keyword = key.encode("latin-1")
    except UnicodeEncodeError:
        keyword = b""
    if not 1 <= len(keyword) <= 79 or b"\0" in keyword:
        raise ValueError(f"a PNG text key is 1 to 79 Latin-1 characters, not {key!r}")
    try:
        return _chunk(b"tEXt", keyword + b"\0" + value.encode("latin-1"))
    except UnicodeEncodeError:
        return _chunk(b"iTXt", keyword + b"\0\0\0\0\0" + value.encode("utf-8"))


def sub_filtered(rows: np.ndarray) -> np.ndarray:
    """(h, w, 3) uint8 rows as PNG stores them with the Sub filter: each row its filter byte, then its
    bytes less the bytes of the pixel to their left (modulo 256)."""
    flat = rows.reshape(rows.shape[0], -1)
    out = np.empty((flat.shape[0], flat.shape[1] + 1), np.uint8)
    out[:, 0] = _SUB
    out[:, 1:4] = flat[:, :3]
    np.subtract(flat[:, 3:], flat[:, :-3], out=out[:, 4:])
    return out


class PngWriter:
    """An RGB PNG of width x height into the binary file `file`, its rows handed over from the top in
    pieces of any height (write_rows); close() ends the file (all rows must have come)."""

    def __init__(self, file, width: int, height: int, text: dict | None = None):
        if not (0 < width < 2 ** 31 and 0 < height < 2 ** 31):
            raise ValueError(f"a PNG is 1 to 2^31 - 1 pixels a side, got {width}x{height}")
        self.file, self.width, self.height = file, width, height
        self.rows = 0              # rows handed over so far
        self._band = np.empty((BAND, width, 3), np.uint8)
        self._filled = 0           # rows waiting in the band
        self._deflate = isal_zlib.compressobj(LEVEL)
        header = [SIGNATURE, _chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)),
                  _chunk(b"sRGB", b"\0"),                                    # perceptual intent
                  _chunk(b"gAMA", struct.pack(">I", 45455)),
                  _chunk(b"cHRM", struct.pack(">8I", 31270, 32900, 64000, 33000, 30000, 60000, 15000, 6000))]
        for key, value in (text or {}).items():
            if not isinstance(value, str):
                raise TypeError(f"a PNG text attribute is a string, {key!r} is {type(value).__name__}")
            header.append(text_chunk(key, value))
        file.write(b"".join(header))

    def write_rows(self, rows: np.ndarray) -> None:
        rows = np.asarray(rows)
        if rows.dtype != np.uint8 or rows.ndim != 3 or rows.shape[1:] != (self.width, 3):
            raise ValueError(f"rows of shape {rows.shape} and type {rows.dtype} are no 8-bit RGB rows "
                             f"{self.width} pixels wide")
        if self.rows + rows.shape[0] > self.height:
            raise ValueError(f"{self.rows + rows.shape[0]} rows handed over for a PNG of {self.height}")
        self.rows += rows.shape[0]
        y = 0
        if self._filled:                                   # complete the band waiting
            take = min(BAND - self._filled, rows.shape[0])
            self._band[self._filled:self._filled + take] = rows[:take]
            self._filled += take
            y = take
            if self._filled == BAND:
                self._compress(self._band)
                self._filled = 0
        whole = y + (rows.shape[0] - y) // BAND * BAND
        for start in range(y, whole, BAND):
            self._compress(rows[start:start + BAND])
        rest = rows.shape[0] - whole
        if rest:
            self._band[:rest] = rows[whole:]
            self._filled = rest

    def _compress(self, band: np.ndarray) -> None:
        self._idat(self._deflate.compress(sub_filtered(band)))

    def _idat(self, data: bytes) -> None:
        if data:            # written in three pieces: the compressed data is not copied
            self.file.write(struct.pack(">I", len(data)) + b"IDAT")
            self.file.write(data)
            self.file.write(struct.pack(">I", isal_zlib.crc32(data, isal_zlib.crc32(b"IDAT"))))

    def close(self) -> None:
        if self.rows != self.height:
            raise ValueError(f"{self.rows} of the PNG's {self.height} rows were handed over")
        if self._filled:
            self._compress(self._band[:self._filled])
            self._filled = 0
        self._idat(self._deflate.flush())
        self.file.write(_chunk(b"IEND", b""))


def write_png_file(pixels: np.ndarray, path, text: dict | None = None) -> Path:
    """(H, W, 3) uint8 `pixels` as the PNG `path` (written in place: callers write atomically)."""
    h, w = pixels.shape[:2]
    with open(path, "wb") as f:
        writer = PngWriter(f, w, h, text)
        writer.write_rows(pixels)
        writer.close()
    return Path(path)
