"""The package's PNG writer (app/output/png.py): a valid 8-bit RGB PNG that libpng (OpenImageIO, Pillow)
decodes to the same pixels, with its text attributes and the sRGB colour space; the same bytes however
the rows are handed over; wrong input refused."""

import io

import numpy as np
import OpenImageIO as oiio
import pytest
from PIL import Image

from app.output.png import BAND, PngWriter, write_png_file


def pixels(h=37, w=29, seed=0):
    y, x = np.mgrid[0:h, 0:w]
    smooth = np.stack([x * 255 // w, y * 255 // h, (x * y) % 256], -1)
    noise = np.random.default_rng(seed).integers(0, 40, (h, w, 3))
    return ((smooth + noise) % 256).astype(np.uint8)


def test_libpng_reads_the_pixels_the_text_and_the_colour_space(tmp_path):
    image = pixels()
    text = {"mandelbulb:scene": '{"name": "front"}', "note": "caf\u00e9 \u2192 \u96ea"}   # not Latin-1: iTXt
    write_png_file(image, tmp_path / "a.png", text)
    buf = oiio.ImageBuf(str(tmp_path / "a.png"))
    assert not buf.has_error
    assert np.array_equal(buf.get_pixels(oiio.UINT8), image)
    assert buf.spec().getattribute("mandelbulb:scene") == text["mandelbulb:scene"]
    assert buf.spec().getattribute("note") == text["note"]
    assert buf.spec().getattribute("oiio:ColorSpace").startswith("srgb")
    with Image.open(tmp_path / "a.png") as im:
        im.verify()                     # every chunk's CRC and the zlib stream
    with Image.open(tmp_path / "a.png") as im:
        assert im.mode == "RGB" and np.array_equal(np.asarray(im), image)
        assert im.info["mandelbulb:scene"] == text["mandelbulb:scene"] and im.info["note"] == text["note"]


@pytest.mark.parametrize("pieces", [[37], [1] * 37, [5, BAND, 3, BAND - 1, 1], [BAND + 1, 20]])
def test_the_bytes_do_not_depend_on_how_the_rows_come(pieces):
    image = pixels()
    files = []
    for split in ([37], pieces):
        f = io.BytesIO()
        w = PngWriter(f, 29, 37, {"k": "v"})
        y = 0
        for n in split:
            w.write_rows(image[y:y + n])
            y += n
        w.close()
        files.append(f.getvalue())
    assert files[0] == files[1]
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(files[1]))), image)


def test_wrong_rows_and_keys_are_refused():
    w = PngWriter(io.BytesIO(), 29, 37)
    with pytest.raises(ValueError, match="no 8-bit RGB rows"):
        w.write_rows(np.zeros((2, 28, 3), np.uint8))
    with pytest.raises(ValueError, match="no 8-bit RGB rows"):
        w.write_rows(np.zeros((2, 29, 3), np.float32))
    w.write_rows(np.zeros((30, 29, 3), np.uint8))
    with pytest.raises(ValueError, match="38 rows handed over"):
        w.write_rows(np.zeros((8, 29, 3), np.uint8))
    with pytest.raises(ValueError, match="30 of the PNG's 37 rows"):
        w.close()
    for key in ("", "k" * 80, "\u96ea"):
        with pytest.raises(ValueError, match="1 to 79 Latin-1"):
            PngWriter(io.BytesIO(), 2, 2, {key: "v"})
    with pytest.raises(TypeError, match="is int"):
        PngWriter(io.BytesIO(), 2, 2, {"k": 3})
