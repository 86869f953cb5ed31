"""Keyframes from the viewer: `n` appends the current view to the path file, `shift+n` plays the path
back in the window (a real glfw window under Xvfb, driven through the handlers with a frozen clock)."""

import imgui_bundle  # noqa: F401  (before glfw: the window and the panel share imgui-bundle's libglfw)
import glfw
import numpy as np
import pytest

from app.output.path import Flight, load_path
from app.view.bindings import PLAYBACK_FPS
from test_viewer import FrozenClock, display, hold, open_viewer, press, shown, window_gl  # noqa: F401 (fixtures)


def test_n_appends_views_and_shift_n_plays_them_back(open_viewer, tmp_path, capsys):
    path_file = tmp_path / "flight.json"
    viewer = open_viewer(path_file=path_file)
    press(viewer, glfw.KEY_N)
    first, first_image = viewer.current_scene(), shown(viewer)
    hold(viewer, glfw.KEY_W, 0.1)
    viewer.on_drag(6, -3)
    press(viewer, glfw.KEY_P)                         # power +0.5: the parameters are keyframed too
    assert viewer.frame()
    press(viewer, glfw.KEY_N)
    second, second_image = viewer.current_scene(), shown(viewer)
    out = capsys.readouterr().out
    assert f"added keyframe 1 to {path_file}" in out and f"added keyframe 2 to {path_file}" in out
    path = load_path(path_file)
    assert [k.camera for k in path.keyframes] == [first.camera, second.camera]
    assert [k.params.power for k in path.keyframes] == [8.0, 8.5]

    press(viewer, glfw.KEY_N, glfw.MOD_SHIFT)
    assert viewer.playback is not None
    assert np.array_equal(viewer.nav.eye, first.camera.eye)
    assert viewer.frame()
    assert np.array_equal(shown(viewer).color, first_image.color)   # starts on the first keyframe
    flight = Flight(path, PLAYBACK_FPS)
    half = flight.duration / 2
    viewer.clock.t += half
    assert viewer.frame()                             # playing: every frame draws
    want = flight.scene_at(half)
    assert np.allclose(viewer.nav.eye, want.camera.eye, rtol=0, atol=1e-9)   # clock sums round
    assert viewer.params.power == pytest.approx(want.params.power, abs=1e-9) and 8.0 < viewer.params.power < 8.5
    middle = shown(viewer).color
    assert not np.array_equal(middle, first_image.color) and not np.array_equal(middle, second_image.color)
    viewer.clock.t += half + 0.5
    assert viewer.frame()
    assert viewer.playback is None                    # ended, on the last keyframe
    assert np.array_equal(viewer.nav.eye, second.camera.eye) and viewer.params == second.params
    end = shown(viewer)
    assert np.abs(end.color - second_image.color).max() < 1e-3 and np.array_equal(end.hit, second_image.hit)
    assert not viewer.frame()                         # and then idle again

    press(viewer, glfw.KEY_N, glfw.MOD_SHIFT)        # shift+n twice: stopped where it was
    viewer.clock.t += 0.2 * flight.duration
    press(viewer, glfw.KEY_N, glfw.MOD_SHIFT)
    assert viewer.playback is None
    eye = viewer.nav.eye.copy()
    viewer.clock.t += 1.0
    viewer.frame()
    assert np.array_equal(viewer.nav.eye, eye)


def test_path_file_problems_are_reported_and_nothing_is_clobbered(open_viewer, tmp_path, capsys):
    other = tmp_path / "notes.json"
    other.write_text("[1, 2]")
    viewer = open_viewer(path_file=other)
    press(viewer, glfw.KEY_N)
    err = capsys.readouterr().err
    assert "mandelbulb: error: keyframe not added:" in err and "not a path file" in err
    assert other.read_text() == "[1, 2]"
    viewer.path_file = tmp_path / "none.json"
    press(viewer, glfw.KEY_N, glfw.MOD_SHIFT)
    assert "mandelbulb: error: cannot play the path: path file" in capsys.readouterr().err
    assert viewer.playback is None
    press(viewer, glfw.KEY_N)                          # one keyframe is not a flight yet
    press(viewer, glfw.KEY_N, glfw.MOD_SHIFT)
    assert "needs a list of at least 2 keyframes" in capsys.readouterr().err
