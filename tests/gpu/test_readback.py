"""The read-back ring returns, in order, exactly what the synchronous read gives: the float Frame of
Renderer.read() (through render_image, with the look's samples), and for PNG and video the 8-bit RGB
that app/output/images.py makes of it, byte for byte. Sizes are odd (37 x 23: a row is no whole
number of words, the image no whole number of 4-pixel groups) so that the packing's edges show."""

import dataclasses

import numpy as np
import OpenImageIO as oiio
import pytest

from app.gpu.antialias import render_image
from app.gpu.readback import Readback
from app.gpu.renderer import Renderer
from app.model.params import Camera
from app.model.look import LOOKS
from app.output.images import frame_to_imagebuf

from helpers import small_scene


def scenes(samples: int, n: int = 5):
    """n views of the front scene, the eye moving round the bulb, with the artist look (sRGB, trap colour)."""
    base = small_scene("front", size=(37, 23), method="accel", shadows=True)
    look = dataclasses.replace(LOOKS["artist"], samples=samples)
    out = []
    for k in range(n):
        a = 0.3 * k
        eye = (2.6 * np.sin(a), -2.6 * np.cos(a), 0.8)
        out.append(dataclasses.replace(base, look=look, camera=Camera(eye=eye, target=(0, 0, 0), up=(0, 0, 1),
                                                                      fov=45)))
    return out


def png_pixels(frame) -> np.ndarray:
    return frame_to_imagebuf(frame, "png").get_pixels(oiio.UINT8)


@pytest.mark.parametrize("samples,depth", [(1, 3), (3, 2)])
def test_the_ring_returns_the_synchronous_frames_in_order(ctx, samples, depth):
    views = scenes(samples)
    r = Renderer(ctx, 37, 23)
    try:
        want = [render_image(r, s) for s in views]
        got = {}
        for kind in ("float", "rgb8"):
            ring = Readback(r, kind, depth=depth)
            taken = []
            for k, s in enumerate(views):
                step = ring.render(s, k)
                assert len(step) == (1 if k >= depth else 0)    # a slot is freed only when the ring comes round
                taken += step
            taken += ring.drain()
            ring.release()
            assert [tag for tag, _ in taken] == list(range(len(views)))
            got[kind] = [pixels for _, pixels in taken]
    finally:
        r.release()
    for w, f in zip(want, got["float"]):
        for name in ("color", "depth", "steps"):
            a, b = getattr(w, name), getattr(f, name)
            assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), name
        assert f.hit.any() and not f.hit.all()               # the bulb and the background, both in view
    for w, p in zip(want, got["rgb8"]):
        assert p.shape == (23, 37, 3) and p.dtype == np.uint8
        assert np.array_equal(p, png_pixels(w))
    assert not np.array_equal(got["rgb8"][0], got["rgb8"][1])   # the views differ: the order is tested


def test_a_ring_of_another_size_is_refused(ctx):
    r = Renderer(ctx, 16, 16)
    try:
        ring = Readback(r, "rgb8")
        r.resize(24, 16)
        with pytest.raises(ValueError, match="16x16"):
            ring.render(small_scene(size=(24, 16)), 0)
        ring.release()
    finally:
        r.release()


def test_rgb8_frames_are_read_into_the_arrays_allocate_gives(ctx):
    """With `allocate` (a frame writer's shared memory) each rgb8 frame lands in the array it returned,
    with the very bytes of the ring's own arrays."""
    views = scenes(1, n=4)
    r = Renderer(ctx, 37, 23)
    given = []

    def allocate(shape):
        given.append(np.full(shape, 7, np.uint8))
        return given[-1]

    try:
        results = {}
        for hook in (None, allocate):
            ring = Readback(r, "rgb8", depth=2, allocate=hook)
            taken = [t for k, s in enumerate(views) for t in ring.render(s, k)] + ring.drain()
            ring.release()
            results[hook] = [pixels for _, pixels in taken]
    finally:
        r.release()
    assert len(given) == 4 and all(p is g for p, g in zip(results[allocate], given))
    assert all(np.array_equal(a, b) for a, b in zip(results[None], results[allocate]))
    assert not np.array_equal(given[0], np.full_like(given[0], 7))
