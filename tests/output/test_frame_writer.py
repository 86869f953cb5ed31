"""Frames written by threads: every submitted frame lands on disk complete and is reported once, in
submission order; a cancelled close leaves only complete frames and no temporary file; PNG frames from
8-bit pixels and from a Frame are the same file, compressed at the fast level; EXR frames hold the Frame."""

import threading
import time

import numpy as np
import OpenImageIO as oiio

from app.gpu.frame import Frame
from app.output import frame_writer
from app.output.frame_writer import FrameWriter


def frame(value: float) -> Frame:
    h, w = 16, 24
    color = np.full((h, w, 4), value, np.float32)
    return Frame(color=color, depth=np.ones((h, w), np.float32), steps=np.ones((h, w), np.float32),
                 timings_ms={}, de_evaluations=None)


def test_every_frame_is_written_and_reported_in_order(tmp_path):
    done = []
    w = FrameWriter(done.append, threads=3)
    for i in range(20):
        w.submit(frame(i / 20), tmp_path / f"f{i:02d}.png", {"mandelbulb:index": str(i)}, i)
    w.close()
    assert done == list(range(20))
    for i in range(20):
        buf = oiio.ImageBuf(str(tmp_path / f"f{i:02d}.png"))
        assert buf.spec().getattribute("mandelbulb:index") == str(i)
        assert abs(float(buf.get_pixels()[0, 0, 0]) - int(i / 20 * 255 + 0.5) / 255) < 1e-6
    assert not list(tmp_path.glob(".*"))


def test_a_cancelled_close_leaves_only_complete_frames(tmp_path, monkeypatch):
    gate = threading.Event()
    original = frame_writer.write_frame_file

    def slow_write(*args, **kwargs):
        gate.wait(5)
        time.sleep(0.01)
        return original(*args, **kwargs)

    monkeypatch.setattr(frame_writer, "write_frame_file", slow_write)
    done = []
    w = FrameWriter(done.append, threads=2)
    for i in range(4):                     # no more than 2 x threads: submit never blocks
        w.submit(frame(0.5), tmp_path / f"f{i}.png", {}, i)
    gate.set()
    w.close(cancel=True)
    written = sorted(p.name for p in tmp_path.glob("f*.png"))
    assert 2 <= len(written) <= 4            # the writes under way finished; queued ones may be dropped
    for name in written:
        assert oiio.ImageBuf(str(tmp_path / name)).get_pixels().shape == (16, 24, 3)
    assert not list(tmp_path.glob(".*"))


def test_png_frames_from_pixels_and_from_frames_are_one_file_at_the_fast_level(tmp_path, rng):
    """The read-back's 8-bit pixels and the Frame they came from make the same PNG file; it holds the
    pixels that images.write_frame writes (OpenImageIO's default level 6), in a file that is larger
    (level 1, Sub filter) but not by much; an EXR frame holds the Frame's floats."""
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
    write_frame(f, tmp_path / "default.png", {"mandelbulb:scene": "{}"})
    assert (tmp_path / "pixels.png").read_bytes() == (tmp_path / "frame.png").read_bytes()
    fast, default = oiio.ImageBuf(str(tmp_path / "pixels.png")), oiio.ImageBuf(str(tmp_path / "default.png"))
    assert np.array_equal(fast.get_pixels(oiio.UINT8), default.get_pixels(oiio.UINT8))
    assert fast.spec().getattribute("mandelbulb:scene") == "{}"
    size, default_size = (tmp_path / "pixels.png").stat().st_size, (tmp_path / "default.png").stat().st_size
    assert default_size < size < 1.5 * default_size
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
