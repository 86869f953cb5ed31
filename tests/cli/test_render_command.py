"""`mandelbulb render`: files written as promised; bad input is one line and exit status 2."""


import numpy as np
import pytest

from app.cli import main
from app.output.images import read_image
from helpers import run_cli



def test_render_png_and_exr(tmp_path):
    png, exr = tmp_path / "f.png", tmp_path / "f.exr"
    assert main(["render", "--scene", "front", "--width", "40", "--height", "30", "--out", str(png)]) == 0
    assert main(["render", "--scene", "front", "--width", "40", "--height", "30", "--method", "classic",
                 "--no-shadows", "--out", str(exr)]) == 0
    pix, channels = read_image(png)
    assert pix.shape == (30, 40, 3)
    pix, channels = read_image(exr)
    assert channels == ("R", "G", "B", "A", "Z", "steps")
    a, z, steps = pix[..., 3], pix[..., 4], pix[..., 5]
    assert np.isinf(z[a == 0]).all() and np.isfinite(z[a == 1]).all()
    assert (a == 1).any() and (a == 0).any()
    assert (steps >= 0).all() and (steps <= 50).all()
    assert not list(tmp_path.glob(".*"))          # no temporary file left behind


def test_flags_override_the_scene(tmp_path):
    """--eye moves the camera: from 3x farther away the bulb covers fewer pixels."""
    near, far = tmp_path / "near.exr", tmp_path / "far.exr"
    base = ["render", "--width", "32", "--height", "32", "--method", "classic", "--no-shadows"]
    assert main([*base, "--out", str(near)]) == 0
    assert main([*base, "--eye", "0,-7.8,2.4", "--out", str(far)]) == 0
    cover = lambda p: (read_image(p)[0][..., 3] == 1).mean()
    assert cover(far) < 0.5 * cover(near)


def test_replacing_a_file_is_reported(tmp_path, capsys):
    out = tmp_path / "x.png"
    out.write_bytes(b"old")
    assert main(["render", "--width", "8", "--height", "8", "--out", str(out)]) == 0
    assert "replaced" in capsys.readouterr().out
    assert out.read_bytes() != b"old"


@pytest.mark.parametrize("args,needle", [
    (["--scene", "nowhere"], "unknown scene"),
    (["--eye", "1,2"], "eye must be three finite numbers"),
    (["--eye", "a,b,c"], "eye must be three finite numbers"),
    (["--alpha", "5"], "alpha must be in"),
    (["--steps", "0"], "steps must be in"),
    (["--block", "4"], "block must be"),
    (["--width", "0"], "width must be"),
    (["--width", "abc"], "invalid int value"),
    (["--method", "fast"], "invalid choice"),
    (["--fov", "200"], "fov must be"),
    (["--up", "0,-1,0.3", "--eye", "0,-3,0.9"], "parallel"),
    (["--out", "/nonexistent-folder/x.png"], "does not exist"),
    (["--out", "x.jpg"], "use a .png or .exr"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, needle):
    r = run_cli("render", "--width", "8", "--height", "8", *args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mandelbulb: error:") and needle in lines[0], r.stderr


def test_unwritable_output_is_one_line():
    """A folder that exists but takes no new files (even for root): /proc."""
    r = run_cli("render", "--width", "8", "--height", "8", "--out", "/proc/x.png")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot write '/proc/x.png'" in lines[0], r.stderr


def test_user_scene_file(tmp_path):
    scene = tmp_path / "mine.json"
    scene.write_text('{"camera": {"eye": [0, -3, 1], "target": [0, 0, 0], "up": [0, 0, 1], "fov": 50},'
                     ' "params": {"iterations": 6}, "width": 16, "height": 12}')
    out = tmp_path / "mine.png"
    assert main(["render", "--scene", str(scene), "--out", str(out)]) == 0
    assert read_image(out)[0].shape == (12, 16, 3)
    scene.write_text('{"camera": {"eye": [0, -3, 1]}, "params": {"iterations": 99}}')
    r = run_cli("render", "--scene", str(scene), "--out", str(out))
    assert r.returncode == 2 and "iterations must be" in r.stderr
    scene.write_text("{not json")
    r = run_cli("render", "--scene", str(scene), "--out", str(out))
    assert r.returncode == 2 and "not readable JSON" in r.stderr


def test_deep_zoom_is_reported_not_silent(tmp_path):
    """A view float32 cannot resolve still renders, with a one-line warning saying why (in float), or
    a note that it renders in double (auto, the default)."""
    r = run_cli("render", "--width", "16", "--height", "16", "--fov", "0.0001", "--precision", "float",
                "--out", str(tmp_path / "z.png"))
    assert r.returncode == 0
    assert "mandelbulb: warning: float32 runs out at this zoom" in r.stderr
    r = run_cli("render", "--width", "16", "--height", "16", "--fov", "0.0001", "--out", str(tmp_path / "z.png"))
    assert r.returncode == 0 and r.stderr.startswith("mandelbulb: note: precision double")
    r = run_cli("render", "--width", "16", "--height", "16", "--out", str(tmp_path / "ok.png"))
    assert "warning" not in r.stderr


@pytest.mark.parametrize("text,needle", [('{"params": {"steps": Infinity}}', "steps must be"),
                                         ('{"shadows": "false"}', "shadows must be true or false")])
def test_bad_scene_values_are_one_line(tmp_path, text, needle):
    scene = tmp_path / "bad.json"
    scene.write_text(text)
    r = run_cli("render", "--scene", str(scene), "--width", "8", "--height", "8", "--out", str(tmp_path / "x.png"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and needle in r.stderr, r.stderr


def test_output_that_is_a_folder_is_refused(tmp_path):
    r = run_cli("render", "--width", "8", "--height", "8", "--out", str(tmp_path))
    assert r.returncode == 2 and "use a .png or .exr" in r.stderr
    folder = tmp_path / "d.png"
    folder.mkdir()
    r = run_cli("render", "--width", "8", "--height", "8", "--out", str(folder))
    assert r.returncode == 2 and "it is a folder" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_scene_description_survives_into_the_file(tmp_path):
    out = tmp_path / "f.exr"
    assert main(["render", "--width", "8", "--height", "8", "--out", str(out)]) == 0
    import OpenImageIO as oiio
    meta = oiio.ImageBuf(str(out)).spec().getattribute("mandelbulb:scene")
    assert "Figure 6.1 a" in meta
