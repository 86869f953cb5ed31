"""Live shader tinkering: `mandelbulb shaders --copy DIR` and `mandelbulb view --shaders DIR`; after an
edit to the DE (fractals/mandelbulb_de.glsl) the navigation's DE is the shader's own (on the GPU), or the title says it is stale."""

import imgui_bundle  # noqa: F401  (before glfw: the window and the panel share imgui-bundle's libglfw)
import glfw
import numpy as np
import pytest

from app.cli import commands as cli
from app.reference.de import de
from app.gpu.shaders import SHADER_DIR
from test_viewer import display, hold, open_viewer, step_until, window_gl  # noqa: F401  (fixtures)

ANCHOR = "    real rPos = length(pos);"


def shipped_files():
    return sorted(p.relative_to(SHADER_DIR) for p in SHADER_DIR.rglob("*") if p.is_file()
                  and p.suffix in cli.SHADER_SUFFIXES)


def test_copy_writes_every_shipped_shader_into_a_new_or_empty_folder(tmp_path, capsys):
    dest = tmp_path / "mine" / "shaders"
    assert cli.main(["shaders", "--copy", str(dest)]) == 0
    assert sorted(p.relative_to(dest) for p in dest.rglob("*") if p.is_file()) == shipped_files()
    assert all((dest / f).read_bytes() == (SHADER_DIR / f).read_bytes() for f in shipped_files())
    assert f"view --shaders {dest}" in capsys.readouterr().out
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli.main(["shaders", "--copy", str(empty)]) == 0 and (empty / "fractals" / "mandelbulb.glsl").exists()


@pytest.mark.parametrize("what", ["non-empty folder", "file"])
def test_copy_never_writes_into_an_existing_folder_or_over_a_file(tmp_path, capsys, what):
    dest = tmp_path / "dest"
    if what == "file":
        dest.write_text("keep me")
    else:
        dest.mkdir()
        (dest / "de.glsl").write_text("keep me")
    assert cli.main(["shaders", "--copy", str(dest)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mandelbulb: error: ")
    assert (dest if what == "file" else dest / "de.glsl").read_text() == "keep me"
    if what != "file":
        assert [p.name for p in dest.iterdir()] == ["de.glsl"]


def test_shaders_without_copy_names_the_shipped_folder(capsys):
    assert cli.main(["shaders"]) == 0
    assert str(SHADER_DIR) in capsys.readouterr().out


def test_view_with_a_missing_shader_folder_is_one_line(tmp_path, capsys):
    assert cli.main(["view", "--shaders", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not a folder" in err[0] and "shaders --copy" in err[0]


def test_after_an_edit_to_de_glsl_the_navigation_flies_on_the_gpu_de_or_says_it_is_stale(open_viewer,
                                                                                        tmp_path):
    """A copy made by `shaders --copy`, viewed with --shaders: the CPU mirror serves while fractals/mandelbulb_de.glsl is
    the shipped one. Edited into a sphere of radius 0.5, the DE at the camera is |eye| - 0.5 (the
    GPU's, float32) and w flies by Eq. 5.3 with it; broken, the title says the DE is stale and the
    mirror stands in; restored, the mirror serves again."""
    dest = tmp_path / "shaders"
    assert cli.main(["shaders", "--copy", str(dest)]) == 0
    viewer = open_viewer("--shaders", str(dest), shader_dir=dest)
    assert viewer.de_source == "CPU mirror" and "(GPU)" not in viewer.title
    eye = viewer.nav.eye.copy()
    assert viewer.camera_de() == de(eye)
    de_glsl = dest / "fractals" / "mandelbulb_de.glsl"
    original = de_glsl.read_text()
    de_glsl.write_text(original.replace(ANCHOR, ANCHOR + "\n    return rPos - 0.5;"))
    step_until(viewer, lambda: viewer.de_source == "GPU")
    sphere = np.linalg.norm(eye) - 0.5
    assert viewer.camera_de() == pytest.approx(sphere, rel=1e-6) and viewer.camera_de() != pytest.approx(de(eye))
    hold(viewer, glfw.KEY_W, 0.05)
    assert np.allclose(viewer.nav.eye - eye, 0.05 * sphere * viewer.nav.forward, rtol=1e-5)
    assert viewer.frame() and "DE" in viewer.title and "(GPU)" in viewer.title

    de_glsl.write_text(original.replace(ANCHOR, "    real rPos = length(pos) +;"))
    step_until(viewer, lambda: viewer.de_source == "stale")
    viewer.frame()
    assert "stale" in viewer.title and "SHADER ERROR" in viewer.title
    assert viewer.camera_de() == de(viewer.nav.eye)

    de_glsl.write_text(original)
    step_until(viewer, lambda: viewer.de_source == "CPU mirror")
    viewer.frame()
    assert "stale" not in viewer.title and "(GPU)" not in viewer.title


def test_the_viewer_flies_the_box_by_its_own_de(open_viewer):
    """`view --scene box`: the window shows the Mandelbox, the navigation's DE is the box's float64
    DE (its CPU mirror, the shipped file), and w flies by Eq. 5.3 with it."""
    from app.reference import mandelbox

    viewer = open_viewer("--scene", "box")
    assert viewer.current_scene().fractal == "mandelbox" and viewer.de_source == "CPU mirror"
    eye = viewer.nav.eye.copy()
    d = float(mandelbox.de(eye, viewer.params.iterations))
    assert viewer.camera_de() == d and d != pytest.approx(float(de(eye)))
    assert 0.3 < viewer.renderer.read().hit.mean() < 0.9            # the box, with sky around it
    hold(viewer, glfw.KEY_W, 0.05)
    assert np.allclose(viewer.nav.eye - eye, 0.05 * d * viewer.nav.forward, rtol=1e-5)


def test_a_scene_file_saved_with_another_fractal_switches_the_view(open_viewer, tmp_path):
    """The scene file's `fractal` changed while viewing: the next frames draw the other fractal and
    the navigation's DE is that fractal's mirror."""
    import json

    from app.reference import mandelbox
    from app.model.params import load_scene

    path = tmp_path / "mine.json"
    d = load_scene("box").to_dict()
    d["fractal"] = "mandelbulb"
    path.write_text(json.dumps(d))
    viewer = open_viewer("--scene", str(path), scene_file=path)
    bulb = viewer.renderer.read().color.copy()
    eye = viewer.nav.eye.copy()
    assert viewer.camera_de() == float(de(eye))
    d["fractal"] = "mandelbox"
    path.write_text(json.dumps(d))
    step_until(viewer, lambda: viewer.fractal == "mandelbox")
    viewer.frame()
    assert viewer.camera_de() == float(mandelbox.de(eye, viewer.params.iterations))
    assert viewer.de_source == "CPU mirror" and not np.array_equal(viewer.renderer.read().color, bulb)
