"""`mandelbulb animate`: every frame written once and atomically, keyframe frames equal `render` of the
keyframe, an interrupted run (SIGTERM, SIGKILL) resumes with only the missing frames and leaves nothing
behind, videos encoded from memory in segments that a killed run keeps, and bad input as one line.
Frames are 32 x 32 to 64 x 48 (llvmpipe)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from app.output.animate import frame_name
from app.cli import main
from app.output.images import read_image
from app.output.path import Flight, load_path
from helpers import ROOT



def write_path(folder: Path, seconds: float = 1.0, size=(32, 32), **extra) -> Path:
    """Two keyframes around the front view, `seconds` apart (keyframe timing); classic, no shadows."""
    d = {"scene": "front", "width": size[0], "height": size[1], "method": "classic", "shadows": False, **extra,
         "keyframes": [
             {"camera": {"eye": [0, -3, 1], "target": [0, 0, 0], "up": [0, 0, 1], "fov": 45}, "time": 0},
             {"camera": {"eye": [2.2, -1.8, 0.6], "target": [0, 0, 0], "up": [0, 0, 1], "fov": 40},
              "params": {"power": 7}, "time": seconds}]}
    path = folder / "flight.json"
    path.write_text(json.dumps(d))
    return path


def frames_in(folder: Path) -> list[Path]:
    return sorted(folder.glob("frame-*.png"))


def pixels_and_scene(path: Path):
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(path))
    return buf.get_pixels(oiio.UINT8), buf.spec().getattribute("mandelbulb:scene")


def test_frames_and_keyframes_equal_render(tmp_path, capsys):
    """Every frame is written; a keyframe's frame holds, byte for byte, the pixels and the scene that
    `render` writes of its view (the file may be compressed otherwise: app/output/frame_writer.py)."""
    path = write_path(tmp_path, seconds=0.5)
    out = tmp_path / "frames"
    assert main(["animate", str(path), "--fps", "20", "--out", str(out)]) == 0
    flight = Flight(load_path(path), 20)          # timing by scale: the path's own times are not used
    n = flight.frame_count
    assert flight.keyframe_frames == [0, n - 1] and n != 11
    frames = frames_in(out)
    assert [p.name for p in frames] == [frame_name(k, n, "png") for k in range(n)]
    assert f"{n} frames ({(n - 1) / 20:.2f} s at 20 fps, scale timing, keyframes at frames 0, {n - 1}); 0 on disk " \
           f"kept; rendering {n}" in capsys.readouterr().err
    keys = load_path(path)
    for k, key in zip((0, n - 1), keys.keyframes):
        scene = tmp_path / f"key{k}.json"
        scene.write_text(keys.scene(key.camera, key.params, key.lights).to_json())
        png = tmp_path / f"key{k}.png"
        assert main(["render", "--scene", str(scene), "--out", str(png)]) == 0
        (got, got_scene), (want, want_scene) = pixels_and_scene(frames[k]), pixels_and_scene(png)
        assert got.shape == (32, 32, 3) and np.array_equal(got, want) and got_scene == want_scene
    images = [read_image(p)[0] for p in frames]
    assert all(im.shape == (32, 32, 3) for im in images)
    assert all(not np.array_equal(a, b) for a, b in zip(images, images[1:]))   # the camera moves every frame
    assert not list(out.glob(".*"))                                             # no temporary file left


def test_resume_after_sigterm_keeps_finished_frames_and_renders_only_the_rest(tmp_path):
    path = write_path(tmp_path, seconds=12.0)
    out = tmp_path / "frames"
    argv = [sys.executable, "-m", "app", "animate", str(path), "--fps", "30", "--keyframe-timing", "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(frames_in(out)) < 30 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert stderr.strip().endswith("mandelbulb: interrupted")
    kept = frames_in(out)
    assert 30 <= len(kept) < 361
    assert not list(out.glob(".*"))                   # the frame being written was finished or removed
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns, p.read_bytes()) for p in kept}
    for p in kept:
        assert read_image(p)[0].shape == (32, 32, 3)  # every finished frame is a whole image

    done = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"361 frames (12.00 s at 30 fps, keyframes timing, keyframes at frames 0, 360); {len(kept)} on disk " \
           f"kept; rendering {361 - len(kept)}" in done.stderr
    assert f"rendered {361 - len(kept)} frames" in done.stdout
    frames = frames_in(out)
    assert len(frames) == 361
    for p in kept:   # not touched: same file, same time, same bytes
        assert (p.stat().st_ino, p.stat().st_mtime_ns, p.read_bytes()) == before[p.name]
    # the frames of the two runs join up: the first frame rendered after the stop follows on
    k = len(kept)
    first_new, last_old = read_image(frames[k])[0], read_image(frames[k - 1])[0]
    assert np.abs(first_new - last_old).mean() < 0.05


def yuv420p(rgb: np.ndarray) -> np.ndarray:
    """A frame as the video stores it: yuv420p planes, BT.709, limited range (app/output/video.py)."""
    import av
    from av.video.reformatter import ColorRange, Colorspace

    return av.VideoFrame.from_ndarray(rgb, format="rgb24").reformat(
        format="yuv420p", dst_colorspace=Colorspace.ITU709, dst_color_range=ColorRange.MPEG).to_ndarray()


def test_a_lossless_video_holds_exactly_the_frames(tmp_path, capsys, monkeypatch):
    """16 frames at 64 x 48 in segments of 8, encoded with CRF 0 (lossless): the video decodes to the
    16 frames, each exactly its PNG frame (--keep-frames) converted to yuv420p, in order; nothing of
    the segments is left; the existing video is not replaced without --replace."""
    import av

    from app.output import video

    monkeypatch.setattr(video, "X264_CRF", 0)
    fps = 8 / video.SEGMENT_SECONDS                          # segments of 8 frames
    path = write_path(tmp_path, seconds=15 / fps, size=(64, 48))
    out = tmp_path / "flight.mp4"
    argv = ["animate", str(path), "--fps", f"{fps:g}", "--keyframe-timing", "--out", str(out)]
    assert main([*argv, "--keep-frames"]) == 0
    assert "0 of 2 segments kept; libx264 (crf 0, preset veryfast, 4 threads)" in capsys.readouterr().err
    pngs = [read_image(p)[0] for p in frames_in(tmp_path / "flight.mp4.frames")]
    assert len(pngs) == 16 and pngs[0].shape == (48, 64, 3)
    rgb = [np.round(p * 255).astype(np.uint8) for p in pngs]
    with av.open(str(out)) as container:
        stream = container.streams.video[0]
        assert stream.average_rate == fps and stream.codec_context.name == "h264"
        assert (stream.codec_context.colorspace, stream.codec_context.color_range) == (1, 1)    # BT.709, limited
        decoded = [f.to_ndarray() for f in container.decode(stream)]
    assert len(decoded) == 16
    for want, got in zip(rgb, decoded):
        assert np.array_equal(got, yuv420p(want))
    assert not np.array_equal(decoded[0], decoded[1])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flight.json", "flight.mp4", "flight.mp4.frames"]
    # again: the existing video is not replaced silently; with --replace it is, without frames this time
    before = out.read_bytes()
    capsys.readouterr()
    assert main(argv) == 2
    assert capsys.readouterr().err == f"mandelbulb: error: {str(out)!r} exists; use --replace to replace it\n"
    assert out.read_bytes() == before
    assert main([*argv, "--replace"]) == 0
    assert out.read_bytes() == before                      # the same frames make the same bytes
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flight.json", "flight.mp4", "flight.mp4.frames"]


def test_a_video_is_close_to_its_frames_at_the_default_quality(tmp_path):
    """CRF 18 (the default): lossy, but every decoded frame is close to its PNG frame and nearer to it
    than to the last frame; a .mkv and a .mov hold the same frames."""
    import av

    path = write_path(tmp_path, seconds=0.4, size=(48, 32))
    for suffix in (".mp4", ".mkv", ".mov"):
        out = tmp_path / f"flight{suffix}"
        # the thesis look: the bound below was set for its smooth colours (the artist look's trap colours
        # lose more to yuv420p's half-resolution chroma at 48 x 32)
        assert main(["animate", str(path), "--fps", "25", "--keyframe-timing", "--out", str(out), "--keep-frames",
                     "--look", "thesis"]) == 0
        pngs = [read_image(p)[0] * 255 for p in frames_in(tmp_path / f"flight{suffix}.frames")]
        with av.open(str(out)) as container:
            stream = container.streams.video[0]
            assert stream.average_rate == 25
            decoded = [f.to_ndarray(format="rgb24") for f in container.decode(stream)]
        assert len(decoded) == len(pngs) == 11
        error = lambda a, b: np.abs(a.astype(float) - b).mean()
        for want, got in zip(pngs, decoded):
            assert error(got, want) < 8
        assert error(decoded[0], pngs[0]) < 0.5 * error(decoded[0], pngs[-1])   # and in order


def run_until(argv, ready, env, timeout=120, kill=signal.SIGKILL, one_cpu=False):
    """Start `mandelbulb animate`, send `kill` once ready() holds; returns the process's result."""
    pre = (lambda: os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})) if one_cpu else None
    proc = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=pre)
    deadline = time.monotonic() + timeout
    while not ready() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(kill)
    stdout, stderr = proc.communicate(timeout=60)
    return proc.returncode, stdout, stderr


def test_a_killed_video_resumes_from_its_segments_and_equals_an_uninterrupted_one(tmp_path):
    """kill -9 once a segment is finished: the next run keeps the finished segments, renders only the
    frames of the others, removes the partial files, and writes the very bytes of an uninterrupted run.
    (One CPU, so that segments are encoded one at a time and the kill comes mid-run.)"""
    from app.output.video import SEGMENT_SECONDS

    fps = 20 / SEGMENT_SECONDS                                    # segments of 20 frames
    path = write_path(tmp_path, seconds=100 / fps, size=(64, 48))  # 101 frames: 5 segments of 20, one of 1
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    base = [sys.executable, "-m", "app", "animate", str(path), "--fps", f"{fps:g}", "--keyframe-timing"]
    out = tmp_path / "a.mp4"
    segments = lambda: sorted(p.name for p in tmp_path.glob(".a.mp4.seg-*") if ".part-" not in p.name)
    code, _, stderr = run_until([*base, "--out", str(out)], lambda: len(segments()) >= 1, env, one_cpu=True)
    assert code == -signal.SIGKILL, stderr
    assert not out.exists()
    kept = segments()
    assert 1 <= len(kept) < 6
    before = {name: (tmp_path / name).read_bytes() for name in kept}

    done = subprocess.run([*base, "--out", str(out)], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    frames = 101 - 20 * len(kept)
    assert f"{len(kept)} of 6 segments kept" in done.stderr and f"rendering {frames}" in done.stderr
    assert f"rendered {frames} frames" in done.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mp4", "flight.json"]   # nothing left behind

    whole = tmp_path / "b.mp4"
    clean = subprocess.run([*base, "--out", str(whole)], cwd=ROOT, env=env, capture_output=True, text=True,
                           timeout=300)
    assert clean.returncode == 0, clean.stderr
    assert out.read_bytes() == whole.read_bytes()
    assert all(len(b) > 0 for b in before.values())


def test_a_killed_flight_leaves_no_partial_frame(tmp_path):
    """kill -9 mid-run of frames: the next run removes the temporary files a killed run leaves (a
    frame's and the manifest's, planted here as well, since a kill need not hit a write) and renders
    only the missing frames."""
    path = write_path(tmp_path, seconds=12.0)
    out = tmp_path / "frames"
    argv = [sys.executable, "-m", "app", "animate", str(path), "--fps", "30", "--keyframe-timing", "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    code, _, stderr = run_until(argv, lambda: len(frames_in(out)) >= 20, env)
    assert code == -signal.SIGKILL, stderr
    kept = len(frames_in(out))
    (out / ".frame-00300.k2j4x8qz.png").write_bytes(b"\x89PNG half a frame")
    (out / ".animation.abcdefgh").write_text("{")
    done = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{kept} on disk kept; rendering {361 - kept}" in done.stderr
    assert len(frames_in(out)) == 361 and not list(out.glob(".*"))


def test_bad_input_is_one_line(tmp_path, capsys, monkeypatch):
    path = write_path(tmp_path)
    cases = [
        (["animate", str(tmp_path / "none.json"), "--out", str(tmp_path / "o")], "path file"),
        (["animate", str(path), "--out", str(tmp_path / "no" / "such")], "does not exist"),
        (["animate", str(path), "--out", str(tmp_path / "v.mp4"), "--width", "33"], "even width and height"),
        (["animate", str(path), "--out", str(tmp_path / "v.mp4"), "--format", "exr"], "--format exr needs"),
        (["animate", str(path), "--out", str(tmp_path / "o"), "--fps", "0"], "fps must be a positive"),
        (["animate", str(path), "--out", str(tmp_path / "o"), "--speed", "-1"], "--speed must be positive"),
        (["animate", str(path), "--out", str(tmp_path / "o"), "--power", "99"], "power must be in"),
        (["animate", str(path), "--out", str(tmp_path / "a.gif")], "not a .gif file"),
        (["animate", str(path), "--out", str(tmp_path / "a.png")], "not a .png file"),
        (["animate", str(path), "--out", str(tmp_path / "no" / "v.mp4")], "does not exist"),
    ]
    for argv, needle in cases:
        capsys.readouterr()
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("mandelbulb: error: ") and err.count("\n") == 1 and needle in err, err
    assert not (tmp_path / "a.gif").exists() and not (tmp_path / "a.png").exists()
    # frames of another animation are not mixed in
    out = tmp_path / "o"
    assert main(["animate", str(path), "--fps", "4", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["animate", str(path), "--fps", "5", "--out", str(out)]) == 2
    assert "holds frames of another animation (its animation.json differs); use --replace" in capsys.readouterr().err
    # without PyAV a video is refused before anything renders
    monkeypatch.setitem(sys.modules, "av", None)
    assert main(["animate", str(path), "--out", str(tmp_path / "v.mp4")]) == 2
    assert capsys.readouterr().err == ("mandelbulb: error: writing a video needs PyAV: pip install -e '.[video]' "
                                       "(or pip install av), or give --out FOLDER for PNG frames\n")
    assert not (tmp_path / "v.mp4.frames").exists() and not list(tmp_path.glob(".v.mp4.*"))


def test_shading_and_precision_flags_reach_every_frame(tmp_path):
    """--ao, --exhausted and --precision act on every frame as they do on `render`: the first frame is
    byte for byte the render of its keyframe with the same flags, and its metadata names the AO."""
    path = write_path(tmp_path, seconds=0.1, size=(24, 24))
    out = tmp_path / "frames"
    flags = ["--ao", "de", "--exhausted", "miss", "--precision", "double"]
    assert main(["animate", str(path), "--fps", "10", "--keyframe-timing", "--out", str(out), *flags]) == 0
    first = frames_in(out)[0]
    keys = load_path(path)
    key = keys.keyframes[0]
    scene = tmp_path / "key.json"
    scene.write_text(keys.scene(key.camera, key.params, key.lights).to_json())
    png = tmp_path / "key.png"
    assert main(["render", "--scene", str(scene), "--out", str(png), *flags]) == 0
    assert np.array_equal(pixels_and_scene(first)[0], pixels_and_scene(png)[0])
    plain = tmp_path / "plain.png"
    assert main(["render", "--scene", str(scene), "--out", str(plain)]) == 0
    assert not np.array_equal(pixels_and_scene(plain)[0], pixels_and_scene(png)[0])   # the flags changed the image
    import OpenImageIO as oiio
    meta = json.loads(oiio.ImageBuf(str(first)).spec().getattribute("mandelbulb:scene"))
    assert (meta["ao"], meta["exhausted"]) == ("de", "miss")


def test_double_frames_are_refused_with_ray(tmp_path, capsys):
    path = write_path(tmp_path, seconds=0.5, size=(8, 8))
    d = json.loads(path.read_text())
    del d["keyframes"][1]["params"]                  # power 8 throughout: double is possible
    path.write_text(json.dumps(d))
    assert main(["animate", str(path), "--fps", "10", "--out", str(tmp_path / "f"), "--precision", "double",
                 "--ray"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("mandelbulb: error: ") and "leave out --ray" in err[0]
    assert not (tmp_path / "f").exists() or not list((tmp_path / "f").glob("frame-*"))


def test_double_is_refused_for_frames_of_a_non_integer_power(tmp_path, capsys):
    """Between keyframes of power 8 and 7 the power is fractional: double cannot render those frames."""
    path = write_path(tmp_path, seconds=0.5, size=(8, 8))
    assert main(["animate", str(path), "--fps", "10", "--out", str(tmp_path / "f"), "--precision", "double"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "integer --power" in err[0]


def test_a_video_that_cannot_be_written_is_one_line(tmp_path, capsys):
    """The join's file-system error (here: the output's name is a folder) is one line and status 2,
    not a traceback; the finished segments are kept, and the next run joins them."""
    path = write_path(tmp_path, seconds=0.5, size=(16, 16))
    (tmp_path / "v.mp4").mkdir()
    assert main(["animate", str(path), "--fps", "10", "--out", str(tmp_path / "v.mp4"), "--replace"]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("mandelbulb: ")]
    assert len(err) == 1 and err[0].startswith("mandelbulb: error: cannot write ") and err[0].endswith(": Is a directory")
    assert list(tmp_path.glob(".v.mp4.seg-*"))
    (tmp_path / "v.mp4").rmdir()
    assert main(["animate", str(path), "--fps", "10", "--out", str(tmp_path / "v.mp4")]) == 0
    assert (tmp_path / "v.mp4").is_file() and not list(tmp_path.glob(".v.mp4.*"))
