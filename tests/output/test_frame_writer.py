"""Frames written by processes: every submitted frame (a Frame, or 8-bit pixels through shared memory)
lands on disk complete and is reported once, in submission order; a cancelled close leaves only
complete frames, no temporary file and no shared memory; a failed write is one line; PNG frames from
8-bit pixels and from a Frame are the same file, compressed at the fast level; EXR frames hold the Frame."""

import time
from multiprocessing import shared_memory

import pytest

import numpy as np
import OpenImageIO as oiio

from app.gpu.frame import Frame
from app.output.frame_writer import FrameWriter


def frame(value: float) -> Frame:
    h, w = 16, 24
    color = np.full((h, w, 4), value, np.float32)
    return Frame(color=color, depth=np.ones((h, w), np.float32), steps=np.ones((h, w), np.float32),
                 timings_ms={}, de_evaluations=None)


def test_every_frame_is_written_and_reported_in_order(tmp_path):
    done = []
    w = FrameWriter(done.append, workers=3)
    pixels = {}
    for i in range(20):
        if i % 2:       # the read-back's 8-bit pixels (shared memory), each frame its own
            pixels[i] = np.random.default_rng(i).integers(0, 256, (16, 24, 3), np.uint8)
        w.submit(pixels.get(i, frame(i / 20)), tmp_path / f"f{i:02d}.png", {"mandelbulb:index": str(i)}, i)
    w.close()
    assert done == list(range(20))
    for i in range(20):
        buf = oiio.ImageBuf(str(tmp_path / f"f{i:02d}.png"))
        assert buf.spec().getattribute("mandelbulb:index") == str(i)
        if i in pixels:
            assert np.array_equal(buf.get_pixels(oiio.UINT8), pixels[i])
        else:
            assert abs(float(buf.get_pixels()[0, 0, 0]) - int(i / 20 * 255 + 0.5) / 255) < 1e-6
    assert not list(tmp_path.glob(".*"))


def test_a_cancelled_close_leaves_only_complete_frames(tmp_path):
    """Large frames, closed with cancel at once: the frames that were written are complete (those reported
    among them), queued ones may be dropped, no temporary file and no shared memory block is left."""
    done = []
    w = FrameWriter(done.append, workers=2)
    images = [np.random.default_rng(i).integers(0, 256, (1200, 1600, 3), np.uint8) for i in range(4)]
    for i, image in enumerate(images):        # no more than 2 x workers: submit never blocks
        w.submit(image, tmp_path / f"f{i}.png", {}, i)
    blocks = [shm.name for shm in w._blocks]
    w.close(cancel=True)
    written = sorted(p.name for p in tmp_path.glob("f*.png"))
    # a frame written before the last submit hands its block on, so there may be fewer blocks than frames
    assert 1 <= len(blocks) <= 4 and len(written) <= 4 and set(done) <= {int(name[1]) for name in written}
    for name in written:
        assert np.array_equal(oiio.ImageBuf(str(tmp_path / name)).get_pixels(oiio.UINT8), images[int(name[1])])
    assert not list(tmp_path.glob(".*"))
    for name in blocks:
        with pytest.raises(FileNotFoundError):
            shared_memory.SharedMemory(name=name)


def test_a_buffer_filled_in_place_is_written_without_a_copy(tmp_path):
    """buffer(): an array in the writer's shared memory; filled in place and submitted, it is the frame
    on disk, and no second block was made to copy it into (six frames: at most six blocks)."""
    w = FrameWriter(lambda index: None, workers=2)
    frames = []
    for i in range(6):
        pixels = w.buffer((16, 24, 3))
        pixels[...] = np.random.default_rng(i).integers(0, 256, pixels.shape, np.uint8)
        frames.append(pixels.copy())
        w.submit(pixels, tmp_path / f"f{i}.png", {}, i)
    names = [shm.name for shm in w._blocks]
    w.close()
    assert 1 <= len(names) <= 6
    for i, want in enumerate(frames):
        assert np.array_equal(oiio.ImageBuf(str(tmp_path / f"f{i}.png")).get_pixels(oiio.UINT8), want)
    for name in names:
        with pytest.raises(FileNotFoundError):
            shared_memory.SharedMemory(name=name)


def test_a_failed_write_is_one_line(tmp_path):
    from app.output.images import ImageError

    w = FrameWriter(lambda index: None, workers=2)
    w.submit(np.zeros((8, 8, 3), np.uint8), tmp_path / "missing" / "f.png", {}, 0)
    with pytest.raises(ImageError, match=r"^cannot write .*f\.png.*") as e:
        w.close()
    assert "\n" not in str(e.value)


def test_png_frames_from_pixels_and_from_frames_are_render_s_file(tmp_path, rng):
    """The read-back's 8-bit pixels and the Frame they came from make the same PNG file, byte for byte
    the file images.write_frame (`render`) writes of the Frame, at the fast level (zlib 1: larger than
    OpenImageIO's default level 6, but not by much); an EXR frame holds the Frame's floats."""
    from app.output.frame_writer import write_frame_file
    from app.output.images import frame_to_imagebuf, write_frame

    h, w = 48, 64
    y, x = np.mgrid[0:h, 0:w]
    color = np.stack([x / w, y / h, 0.5 + 0.5 * np.sin(x / 5.0) * np.cos(y / 7.0), np.ones((h, w))], -1)
    f = Frame(color=(color + rng.normal(0, 0.01, color.shape)).clip(0, 1).astype(np.float32),
              depth=(1 + x / w).astype(np.float32), steps=(x % 17).astype(np.float32))
    rgb8 = frame_to_imagebuf(f, "png").get_pixels(oiio.UINT8)
    write_frame_file(rgb8, tmp_path / "pixels.png", {"mandelbulb:scene": "{}"})
    write_frame_file(f, tmp_path / "frame.png", {"mandelbulb:scene": "{}"})
    write_frame(f, tmp_path / "render.png", {"mandelbulb:scene": "{}"})
    assert (tmp_path / "pixels.png").read_bytes() == (tmp_path / "frame.png").read_bytes() \
        == (tmp_path / "render.png").read_bytes()
    fast = oiio.ImageBuf(str(tmp_path / "pixels.png"))
    assert np.array_equal(fast.get_pixels(oiio.UINT8), rgb8)
    assert fast.spec().getattribute("mandelbulb:scene") == "{}"
    level6 = frame_to_imagebuf(f, "png")
    level6.specmod().attribute("png:compressionLevel", 6)
    level6.specmod().attribute("png:filter", 0)
    level6.write(str(tmp_path / "level6.png"), "png")
    size, level6_size = (tmp_path / "pixels.png").stat().st_size, (tmp_path / "level6.png").stat().st_size
    assert level6_size < size < 1.5 * level6_size
    write_frame_file(f, tmp_path / "frame.exr")
    exr = oiio.ImageBuf(str(tmp_path / "frame.exr"))
    assert exr.spec().channelnames == ("R", "G", "B", "A", "Z", "steps")
    assert np.array_equal(exr.get_pixels(oiio.FLOAT)[..., :4], f.color)
    assert not list(tmp_path.glob(".*"))


def test_the_warm_up_runs_for_its_frames_and_its_time():
    """A GPU that idled clocks down: timing starts only after warm-up frames for at least WARMUP_S."""
    from app.gpu.frame_timing import warm_up

    class Counter:
        n = 0

        def render(self, scene):
            self.n += 1
            time.sleep(0.002)

    class Ctx:
        def finish(self):
            pass

    r = Counter()
    started = time.perf_counter()
    warm_up(Ctx(), r, None, 3, seconds=0.05)
    assert time.perf_counter() - started >= 0.05 and r.n >= 3
    r2 = Counter()
    warm_up(Ctx(), r2, None, 3, seconds=0.0)
    assert r2.n == 3


def test_the_sm_clock_is_read_from_nvidia_smi_or_is_none(tmp_path, monkeypatch):
    from app.gpu.clocks import sm_clocks

    monkeypatch.setenv("PATH", str(tmp_path))
    assert sm_clocks() is None                            # no nvidia-smi: llvmpipe, CI
    fake = tmp_path / "nvidia-smi"
    fake.write_text("#!/bin/sh\necho '450, 1980'\necho '1755, 1980'\n")
    fake.chmod(0o755)
    assert sm_clocks() == (450.0, 1980.0)                 # the first GPU's
    fake.write_text("#!/bin/sh\necho '[N/A], [N/A]'\n")
    assert sm_clocks() is None


def test_a_configuration_timed_at_a_low_clock_is_warmed_longer_and_timed_again(monkeypatch):
    """The clock read after the frames is below 90 % of the maximum twice, then at it: three timings,
    each warm-up twice as long as the one before, and the last timing is the result."""
    from app.gpu import frame_timing

    clocks = iter([(450.0, 1980.0), (900.0, 1980.0), (1980.0, 1980.0)])
    warmups = []

    def once(ctx, renderer, scene, frames, warmup, warmup_s):
        warmups.append(warmup_s)
        return {"ms": {"median": len(warmups)}}

    monkeypatch.setattr(frame_timing, "sm_clocks", lambda: next(clocks))
    monkeypatch.setattr(frame_timing, "_time_once", once)
    r = frame_timing.time_frames(None, None, None, 10, 3, warmup_s=0.5)
    assert warmups == [0.5, 1.0, 2.0] and r["ms"]["median"] == 3 and r["clock_attempts"] == 3
    assert r["sm_clock_mhz"] == 1980.0
    monkeypatch.setattr(frame_timing, "sm_clocks", lambda: None)      # no nvidia-smi: one timing
    warmups.clear()
    assert frame_timing.time_frames(None, None, None, 10, 3)["clock_attempts"] == 1 and len(warmups) == 1


def test_too_little_shared_memory_sends_frames_through_the_pipe(tmp_path, monkeypatch, capsys):
    """/dev/shm with room for one frame's block (and the reserve): two read-back buffers lent at once get
    that block and a plain array, a frame copied in while the block is lent goes pickled; every frame
    lands complete, and the run is told once why it is slower."""
    from app.output import frame_writer

    shape = (120, 160, 3)
    monkeypatch.setattr(frame_writer, "shm_free", lambda: int(np.prod(shape)) + frame_writer.SHM_RESERVE)
    w = FrameWriter(lambda index: None, workers=2)
    images = [np.random.default_rng(i).integers(0, 256, shape, np.uint8) for i in range(3)]
    lent = [w.buffer(shape), w.buffer(shape)]
    assert len(w._blocks) == 1 and len(w._lent) == 1        # the second is no shared memory
    for pixels, image in zip(lent, images):
        pixels[...] = image
    w.submit(images[2], tmp_path / "f2.png", {}, 2)          # the block is lent: pickled
    for i, pixels in enumerate(lent):
        w.submit(pixels, tmp_path / f"f{i}.png", {}, i)
    w.close()
    for i, image in enumerate(images):
        assert np.array_equal(oiio.ImageBuf(str(tmp_path / f"f{i}.png")).get_pixels(oiio.UINT8), image)
    err = capsys.readouterr().err
    assert err.count("through pipes") == 1 and "/dev/shm has" in err


def test_no_room_at_all_makes_no_block(tmp_path, monkeypatch):
    from app.output import frame_writer

    monkeypatch.setattr(frame_writer, "shm_free", lambda: 0)
    w = FrameWriter(lambda index: None, workers=2)
    image = np.full((8, 8, 3), 7, np.uint8)
    w.submit(w.buffer(image.shape) * 0 + image, tmp_path / "a.png", {}, 0)
    w.submit(image, tmp_path / "b.png", {}, 1)
    assert w._blocks == []
    w.close()
    for name in ("a.png", "b.png"):
        assert np.array_equal(oiio.ImageBuf(str(tmp_path / name)).get_pixels(oiio.UINT8), image)
