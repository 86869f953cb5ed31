"""Videos in segments (app/output/video.py), from synthetic frames at 64 x 48: the same frames make the
same file whatever the order they come in and however many segments are encoded at once; a run keeps
exactly the segments it would write and removes every other file of its output's; the encoder falls
back to libx264 where no hardware encoder opens."""

import dataclasses

import numpy as np

from app.output import video

import av


def frames(n: int, seed: int = 7) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    base = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
    return [np.roll(base, 3 * k, axis=1) for k in range(n)]


#: the rate at which a segment holds 8 frames
FPS = 8 / video.SEGMENT_SECONDS


def encode(out, pixels, order, parallel=1, ids=None):
    enc = dataclasses.replace(video.x264(), parallel=parallel)
    v = video.SegmentedVideo(out, ids or [f"frame {k}" for k in range(len(pixels))], FPS, (64, 48), enc)
    v.prepare()
    for k in order(v):
        v.add(k, pixels[k])
    v.close()
    assert v.complete()
    v.join()
    return v


def test_the_same_frames_make_the_same_file_in_any_order(tmp_path):
    pixels = frames(21)                                   # segments of 8: 8, 8, 5 frames
    encode(tmp_path / "a.mp4", pixels, lambda v: v.missing_frames())
    shuffled = list(np.random.default_rng(1).permutation(21))
    encode(tmp_path / "b.mp4", pixels, lambda v: shuffled)              # as Ray tasks arrive
    v = encode(tmp_path / "c.mp4", pixels, lambda v: v.missing_frames(), parallel=3)
    assert (tmp_path / "a.mp4").read_bytes() == (tmp_path / "b.mp4").read_bytes() == (tmp_path / "c.mp4").read_bytes()
    assert v.ranges == [(0, 8), (8, 16), (16, 21)]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mp4", "b.mp4", "c.mp4"]   # the segments removed
    with av.open(str(tmp_path / "a.mp4")) as c:
        assert len(list(c.decode(c.streams.video[0]))) == 21


def test_interleaved_order_takes_the_missing_segments_a_few_at_a_time():
    enc = dataclasses.replace(video.x264(), parallel=2)
    v = video.SegmentedVideo(video.Path("/nonexistent/x.mp4"), [str(k) for k in range(20)], FPS, (64, 48), enc)
    assert v.ranges == [(0, 8), (8, 16), (16, 20)]
    order = v.missing_frames()
    assert order[:6] == [0, 8, 1, 9, 2, 10] and order[16:] == [16, 17, 18, 19]
    assert sorted(order) == list(range(20))


def test_a_run_keeps_its_own_segments_and_removes_the_rest(tmp_path):
    pixels = frames(16)
    ids = [f"frame {k}" for k in range(16)]
    enc = video.x264()
    v = video.SegmentedVideo(tmp_path / "a.mp4", ids, FPS, (64, 48), enc)
    v.prepare()
    for k in range(8):                                   # the first segment only, as a killed run leaves it
        v.add(k, pixels[k])
    v.close()
    assert v.paths[0].exists() and not v.paths[1].exists()
    stale = [tmp_path / ".a.mp4.seg-00001.part-abcdefgh.mp4", tmp_path / ".a.mp4.part-abcdefgh.mp4",
             tmp_path / ".a.mp4.seg-00001.0123456789abcdef.mp4"]
    for p in stale:
        p.write_bytes(b"partial")
    other = tmp_path / ".b.mp4.seg-00000.0123456789abcdef.mp4"     # another output's: not touched
    other.write_bytes(b"b's")
    again = video.SegmentedVideo(tmp_path / "a.mp4", ids, FPS, (64, 48), enc)
    assert again.paths == v.paths
    assert again.prepare() == (1, 3) and again.missing_frames() == list(range(8, 16))
    assert not any(p.exists() for p in stale) and other.exists()
    # a changed frame changes its segment's name only
    changed = video.SegmentedVideo(tmp_path / "a.mp4", ids[:12] + ["another"] + ids[13:], FPS, (64, 48), enc)
    assert changed.paths[0] == v.paths[0] and changed.paths[1] != v.paths[1]
    # other settings name every segment anew
    other_crf = video.Encoder("libx264", {**enc.options, "crf": "20"}, enc.threads, enc.parallel)
    assert video.SegmentedVideo(tmp_path / "a.mp4", ids, FPS, (64, 48), other_crf).paths[0] != v.paths[0]
    assert again.prepare(replace=True) == (0, 1) and not v.paths[0].exists()


def test_the_encoder_falls_back_to_libx264():
    assert not video.opens("no_such_encoder", {})
    assert video.opens("libx264", {"preset": "veryfast"})
    e = video.choose_encoder(("no_such_encoder",))
    assert e.codec == "libx264" and e.threads == video.X264_THREADS and e.parallel >= 1
    assert e.options == {"crf": str(video.X264_CRF), "preset": video.X264_PRESET}
