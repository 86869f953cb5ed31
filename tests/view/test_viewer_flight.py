"""Reduced-resolution flight in the live viewer (Xvfb + llvmpipe): while the camera moves, frames
are drawn by a second renderer at the controller's scale and upscaled; once it stops, the view is
refined at full size. The frame time is injected (viewer.flight.measure), so the scale follows a
known clock rather than llvmpipe's speed."""

import imgui_bundle  # noqa: F401  (before glfw: the window and the panel share imgui-bundle's libglfw)
import glfw
import numpy as np
import pytest

from app.cli import commands as cli
from app.view.flight import ladder_scale
from app.gpu.renderer import Renderer
from test_viewer import display, open_viewer, press, shown, window_gl  # noqa: F401  (fixtures)

WIDTH, HEIGHT = 96, 64


def fly_frames(viewer, key, frames, dt=0.02):
    viewer.on_key(key, glfw.PRESS, 0)
    for _ in range(frames):
        viewer.clock.t += dt
        assert viewer.frame()
    return viewer


def test_slow_frames_fly_at_a_reduced_scale_and_the_view_refines_when_it_stops(open_viewer):
    """50 ms frames against the 16 ms target: the scale drops to 0.5 (the ladder step below
    sqrt(0.85 x 16 / 50) = 0.52), the window shows the 48 x 32 image upscaled, the title and the panel
    say so; at the release the same view is drawn at full size, identical to `render`'s image."""
    viewer = open_viewer("--width", str(WIDTH), "--height", str(HEIGHT), flight=True)
    viewer.flight.measure = lambda timings, wall_ms: 50.0
    viewer.on_key(glfw.KEY_W, glfw.PRESS, 0)
    viewer.clock.t += 0.02
    assert viewer.frame()                          # the first moving frame: still at full size
    assert viewer.flight.scale == pytest.approx(ladder_scale(8)) == 0.5
    viewer.clock.t += 0.02
    assert viewer.frame()
    assert viewer.shown_size == (48, 32) and viewer.flight.renderer.width == 48
    assert "scale 0.50" in viewer.title and "flying at 48x32 of 96x64 (scale 0.50)" in viewer.resolution_text()
    small = viewer.flight.renderer.read()
    press(viewer, glfw.KEY_TAB)                    # the panel off: the window is the image alone
    window = viewer.window_pixels().astype(float) / 255
    # the upscaled image: each 2 x 2 block of the window averages to about its reduced pixel
    blocks = window.reshape(32, 2, 48, 2, 3).mean(axis=(1, 3))
    assert np.mean(np.abs(blocks - small.color[..., :3])) < 0.03
    assert viewer.renderer.read().color.shape == (HEIGHT, WIDTH, 4)
    viewer.clock.t += 0.02
    viewer.on_key(glfw.KEY_W, glfw.RELEASE, 0)
    assert viewer.frame()                          # stopped: refined at full size
    assert viewer.shown_size == (WIDTH, HEIGHT) and "scale 1" in viewer.title
    assert not viewer.frame()
    reference = Renderer(viewer.ctx, WIDTH, HEIGHT)
    try:
        reference.render(viewer.current_scene())
        want = reference.read()
    finally:
        reference.release()
    assert np.array_equal(shown(viewer).color, want.color)
    assert np.abs(viewer.window_pixels().astype(int) - np.round(want.color[..., :3] * 255)).max() <= 1


def test_fast_frames_climb_back_to_full_size_and_the_scale_is_kept_between_flights(open_viewer):
    assert cli.build_parser().parse_args(["view", "--target-ms", "20"]).target_ms == 20.0
    viewer = open_viewer("--width", str(WIDTH), "--height", str(HEIGHT), flight=True, target_ms=20.0)
    assert viewer.flight.target_ms == 20.0
    viewer.flight.measure = lambda timings, wall_ms: 200.0
    fly_frames(viewer, glfw.KEY_A, 8)          # 1 -> 0.27 (sqrt(0.85 x 20 / 200)), settle, -> 0.1
    viewer.on_key(glfw.KEY_A, glfw.RELEASE, 0)
    low = viewer.flight.scale
    assert low <= 0.25
    assert viewer.frame() and viewer.shown_size == (WIDTH, HEIGHT)
    viewer.flight.measure = lambda timings, wall_ms: 14.0       # inside the band: the scale is kept
    fly_frames(viewer, glfw.KEY_D, 6)
    viewer.on_key(glfw.KEY_D, glfw.RELEASE, 0)
    assert viewer.flight.scale == low
    viewer.flight.measure = lambda timings, wall_ms: 1.0
    fly_frames(viewer, glfw.KEY_D, 60)         # 3 ladder steps up per measurement acted on
    assert viewer.flight.scale == 1.0 and viewer.shown_size == (WIDTH, HEIGHT)


def test_drags_and_the_orbiting_light_fly_reduced_too_and_a_capture_is_full_size(open_viewer, tmp_path):
    viewer = open_viewer("--width", str(WIDTH), "--height", str(HEIGHT), flight=True)
    viewer.flight.measure = lambda timings, wall_ms: 100.0
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    x, y = glfw.get_cursor_pos(viewer.window)       # where the drag starts (the pointer's position)
    for dx in (3, 6, 9):
        viewer.on_cursor(x + dx, y)
        assert viewer.frame()
    assert viewer.moving() and viewer.shown_size[0] < WIDTH
    press(viewer, glfw.KEY_C)                                    # saved at full size while dragging
    assert (tmp_path / "captures" / "front-001.png").exists()
    assert shown(viewer).color.shape == (HEIGHT, WIDTH, 4)
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    viewer.frame()
    assert viewer.shown_size == (WIDTH, HEIGHT)
    press(viewer, glfw.KEY_O)                                    # the light orbits: an animation
    viewer.clock.t += 0.05
    assert viewer.frame() and viewer.shown_size[0] < WIDTH
    press(viewer, glfw.KEY_O)
    assert viewer.frame() and viewer.shown_size == (WIDTH, HEIGHT)


def test_with_the_flight_off_moving_frames_are_full_size(open_viewer):
    viewer = open_viewer("--width", str(WIDTH), "--height", str(HEIGHT), flight=True)
    viewer.flight.measure = lambda timings, wall_ms: 100.0
    viewer.flight.enabled = False
    fly_frames(viewer, glfw.KEY_W, 3)
    assert viewer.flight.scale == 1.0 and viewer.shown_size == (WIDTH, HEIGHT) and viewer.flight.renderer is None


@pytest.mark.parametrize("value", ["0", "-3", "fast", "nan", "2000"])
def test_a_bad_target_is_one_line(value, capsys):
    assert cli.main(["view", "--target-ms", value]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mandelbulb: error: argument --target-ms: must be a number")
