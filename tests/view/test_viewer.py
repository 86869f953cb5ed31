"""The live viewer in a real glfw window (Xvfb + llvmpipe), driven through its event handlers.

Windows are 64 x 64 (llvmpipe is slow). Motion uses a frozen clock that the tests advance, so every
Eq. 5.3 step has a known frame time. The display is pytest-xvfb's; without Xvfb the tests fail (they
are not skipped) and say what to install.
"""

import json
import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import imgui_bundle  # noqa: F401  (before glfw: the window and the panel share imgui-bundle's libglfw)
import glfw
import numpy as np
import pytest

from app.model import camera as cam
from app.cli import commands as cli
from app.reference.de import de, march
from app.gpu.de_probe import gpu_de
from app.output.images import read_image
from app.view.navigation import MIN_DE, SPEED_RANGE, orbit
from app.model.params import RenderParams, load_scene, scene_from_dict
from app.reference.precision import march_rays
from app.gpu.renderer import Renderer
from app.view.bindings import POLL_INTERVAL_S, bindings_markdown
from app.view.viewer import Viewer
from helpers import ROOT

SIZE = 64


@pytest.fixture(scope="module")
def display(xvfb):
    """The X display: pytest-xvfb's virtual one for the whole run (pyproject sets it to 24 bits), or
    the caller's under --no-xvfb. Without either the tests fail (they are not skipped)."""
    if not os.environ.get("DISPLAY"):
        pytest.fail("the viewer tests open a real window and need an X server: install Debian's xvfb "
                    "(pytest-xvfb then starts one) or run with --no-xvfb and DISPLAY set")
    return os.environ["DISPLAY"]


@pytest.fixture
def window_gl(display, gl_context):
    """glvnd allows one current context per thread across EGL and GLX: the session's EGL context
    (conftest) is released while a window's GLX context is current, and made current again after."""
    gl_context.__exit__(None, None, None)
    yield
    gl_context.__enter__()


class FrozenClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


@pytest.fixture
def open_viewer(window_gl, tmp_path):
    opened = []

    def open_(*argv, flight=False, **kwargs):
        """flight: reduced-resolution flight on (its scale would otherwise follow llvmpipe's speed,
        and whether a moving frame is reduced would depend on the machine's load)."""
        args = cli.build_parser().parse_args(["view", "--width", str(SIZE), "--height", str(SIZE), *argv])
        kwargs.setdefault("captures_dir", tmp_path / "captures")
        kwargs.setdefault("clock", FrozenClock())
        viewer = Viewer(cli.scene_from_args(args), **kwargs)
        viewer.flight.enabled = flight
        opened.append(viewer)
        assert viewer.frame()
        return viewer

    yield open_
    for viewer in opened:
        viewer.close()


def press(viewer, key, mods=0):
    viewer.on_key(key, glfw.PRESS, mods)
    viewer.on_key(key, glfw.RELEASE, mods)


def hold(viewer, key, seconds):
    """Hold a key for `seconds` of the frozen clock, no frame in between (the motion is integrated at release)."""
    viewer.on_key(key, glfw.PRESS, 0)
    viewer.clock.t += seconds
    viewer.on_key(key, glfw.RELEASE, 0)


def shown(viewer):
    return viewer.renderer.read()


def rotated_image(image, degrees):
    """image sampled at R(degrees) p about the centre (x right, y up), nearest pixel, edges clamped."""
    h, w = image.shape[:2]
    y, x = np.mgrid[0:h, 0:w]
    px, py = x + 0.5 - w / 2, h / 2 - (y + 0.5)
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    qx, qy = c * px - s * py, s * px + c * py
    i = np.clip(np.floor(qx + w / 2), 0, w - 1).astype(int)
    j = np.clip(np.floor(h / 2 - qy), 0, h - 1).astype(int)
    return image[j, i]


def step_until(viewer, condition, limit_s=2.0):
    """Run the real loop (glfw waits, file polls) until condition(); returns the seconds it took."""
    started = time.monotonic()
    while not condition():
        assert time.monotonic() - started < limit_s, "timed out"
        viewer.step()
    return time.monotonic() - started


def test_first_frame_is_the_render_command_image_and_the_title_reports(open_viewer):
    """Same renderer, same defaults: the window's first frame equals what `render` draws of the scene;
    the title shows fps, each pass's GPU ms, method and block, and the DE at the camera."""
    viewer = open_viewer()
    assert viewer.frames_rendered == 1 and viewer.presents == 1
    args = cli.build_parser().parse_args(["render", "--width", str(SIZE), "--height", str(SIZE)])
    reference = Renderer(viewer.ctx, SIZE, SIZE)
    try:
        reference.render(cli.scene_from_args(args))
        want = reference.read()
    finally:
        reference.release()
    got = shown(viewer)
    assert np.array_equal(got.color, want.color) and np.array_equal(got.depth, want.depth)
    assert 0.2 < got.hit.mean() < 0.9
    title = glfw.get_window_title(viewer.window)
    assert title == viewer.title
    assert re.search(r"\d+\.\d fps", title)
    assert re.search(r"pass1 \d+\.\d\d pass2 \d+\.\d\d pass3 \d+\.\d\d ms", title)
    assert "accel 3x3" in title and "shadows on" in title
    shown_de = float(re.search(r"DE (\S+)", title).group(1))
    assert shown_de == pytest.approx(de(load_scene("front").camera.eye), rel=1e-3)


def test_mouse_drag_rotates_the_view(open_viewer):
    """A drag of 8 px right in a 64 px window yaws the view 45/8 degrees right about the scene's up:
    the bulb moves left in the image."""
    viewer = open_viewer()
    before = shown(viewer)
    f0, r0 = viewer.nav.forward.copy(), viewer.nav.right.copy()
    x, y = glfw.get_cursor_pos(viewer.window)
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    viewer.on_cursor(x + 8, y)
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    assert np.allclose(viewer.nav.forward, orbit(f0, viewer.nav.up, -math.radians(45 / 8), 0), atol=1e-12)
    assert viewer.nav.forward @ r0 > 0
    f1 = viewer.nav.forward.copy()
    viewer.on_cursor(x + 40, y + 20)   # button up: no rotation
    assert np.array_equal(viewer.nav.forward, f1)
    assert viewer.frame()
    after = shown(viewer)
    column = lambda frame: np.nonzero(frame.hit)[1].mean()
    assert column(after) < column(before) - 2


def test_w_moves_forward_by_speed_times_frame_time_times_de(open_viewer):
    """Eq. 5.3 with the DE at the camera; the numpy DE used there agrees with the shader's DE."""
    viewer = open_viewer()
    eye0, f = viewer.nav.eye.copy(), viewer.nav.forward.copy()
    d0 = viewer.camera_de()
    viewer.on_key(glfw.KEY_W, glfw.PRESS, 0)
    viewer.clock.t += 0.05
    assert viewer.frame()                                  # held: the frame moves and renders
    assert np.allclose(viewer.nav.eye - eye0, 0.05 * d0 * f, rtol=0, atol=1e-12)
    eye1, d1 = viewer.nav.eye.copy(), viewer.camera_de()
    assert d1 < d0
    viewer.clock.t += 0.02
    viewer.on_key(glfw.KEY_W, glfw.RELEASE, 0)             # the 0.02 s up to the release still count
    assert np.allclose(viewer.nav.eye - eye1, 0.02 * d1 * f, rtol=0, atol=1e-12)
    assert viewer.frame() and not viewer.frame()           # released: nothing more to draw
    viewer.on_scroll(0, 1)                                 # wheel: speed x1.25
    eye2, d2 = viewer.nav.eye.copy(), viewer.camera_de()
    hold(viewer, glfw.KEY_DOWN, 0.04)                      # arrow down = back
    assert np.allclose(viewer.nav.eye - eye2, -1.25 * 0.04 * d2 * f, rtol=0, atol=1e-12)
    eye3, d3 = viewer.nav.eye.copy(), viewer.camera_de()
    hold(viewer, glfw.KEY_A, 0.04)                         # left
    assert np.allclose(viewer.nav.eye - eye3, -1.25 * 0.04 * d3 * viewer.nav.right, rtol=0, atol=1e-12)
    eyes = np.array([eye0, eye1, eye2, eye3])
    shader = gpu_de(viewer.ctx, eyes, viewer.params)
    assert np.allclose(shader, [d0, d1, d2, d3], rtol=1e-4)
    assert f"DE {viewer.camera_de():.4g}" in (viewer.frame() and viewer.title)


def test_up_down_roll_and_zoom_keys(open_viewer):
    """q / page_up fly up along the image's up (Eq. 5.3), z / page_down down; , and . roll at 45 degrees
    per second while held; = and - zoom the field of view by 1.1 a press (repeating while held). Speed
    and fov stay while flying, the title shows them, and the zoomed view shows the bulb larger."""
    viewer = open_viewer()
    before = shown(viewer)
    eye0, up0, d0 = viewer.nav.eye.copy(), viewer.nav.image_up.copy(), viewer.camera_de()
    hold(viewer, glfw.KEY_Q, 0.05)
    assert np.allclose(viewer.nav.eye - eye0, 0.05 * d0 * up0, rtol=0, atol=1e-12)
    eye1, d1 = viewer.nav.eye.copy(), viewer.camera_de()
    hold(viewer, glfw.KEY_PAGE_DOWN, 0.05)
    assert np.allclose(viewer.nav.eye - eye1, -0.05 * d1 * up0, rtol=0, atol=1e-12)
    forward = viewer.nav.forward.copy()
    hold(viewer, glfw.KEY_PERIOD, 0.1)
    hold(viewer, glfw.KEY_PERIOD, 0.1)
    assert viewer.nav.roll == pytest.approx(math.radians(9))
    assert np.array_equal(viewer.nav.forward, forward)
    assert viewer.frame() and "roll 9 " in viewer.title
    # banked right, the image turned anticlockwise: pixel p of it shows what pixel R(-9 deg) p showed
    rolled = shown(viewer).hit
    agree = {sign: np.mean(rolled == rotated_image(before.hit, sign * 9.0)) for sign in (1, -1)}
    assert agree[-1] > 0.97 and agree[-1] > agree[1] + 0.02, agree
    viewer.on_key(glfw.KEY_COMMA, glfw.PRESS, 0)       # held together with w: rolls back while flying
    viewer.on_key(glfw.KEY_W, glfw.PRESS, 0)
    for _ in range(2):
        viewer.clock.t += 0.1
        assert viewer.frame()
    viewer.on_key(glfw.KEY_W, glfw.RELEASE, 0)
    viewer.on_key(glfw.KEY_COMMA, glfw.RELEASE, 0)
    assert viewer.nav.roll == pytest.approx(0.0, abs=1e-12) and "roll" not in viewer.title
    viewer.on_scroll(0, 1)
    viewer.on_key(glfw.KEY_EQUAL, glfw.PRESS, 0)
    viewer.on_key(glfw.KEY_EQUAL, glfw.REPEAT, 0)      # held: the zoom repeats
    viewer.on_key(glfw.KEY_EQUAL, glfw.RELEASE, 0)
    assert viewer.nav.fov == pytest.approx(45 / 1.21)
    press(viewer, glfw.KEY_MINUS)
    assert viewer.nav.fov == pytest.approx(45 / 1.1)
    hold(viewer, glfw.KEY_W, 0.02)
    hold(viewer, glfw.KEY_S, 0.02)
    assert viewer.nav.fov == pytest.approx(45 / 1.1) and viewer.nav.speed == pytest.approx(1.25)
    assert viewer.frame() and "speed 1.25 fov 40.9 |" in viewer.title
    assert viewer.current_scene().camera.fov == pytest.approx(45 / 1.1)
    assert shown(viewer).hit.mean() > before.hit.mean() * 1.1   # magnified: the bulb fills more pixels


def test_camera_cannot_pass_into_the_surface(open_viewer):
    """300 full-speed presses of W straight at the bulb: the camera ends just outside the surface
    (DE within a few MIN_DE) and never beyond the first surface point on its ray; the view then is the
    surface right ahead."""
    viewer = open_viewer()
    for _ in range(60):
        viewer.on_scroll(0, 1)
    assert viewer.nav.speed == SPEED_RANGE[1]
    eye0, f = viewer.nav.eye.copy(), viewer.nav.forward.copy()
    t_surface, _, hit = march(eye0, f, RenderParams(alpha=1e-6, steps=1000))
    assert hit
    along = []
    for _ in range(300):
        hold(viewer, glfw.KEY_W, 0.1)
        along.append(viewer.nav.eye.copy())
    d = viewer.camera_de()
    assert MIN_DE <= d < 10 * MIN_DE
    assert np.linalg.norm(viewer.nav.eye - eye0) < t_surface
    along = np.array(along)
    clear = de(along) > 0.01   # where float32 is not yet rounding noise, the shader's DE agrees
    assert clear.sum() >= 3
    assert np.allclose(gpu_de(viewer.ctx, along[clear], viewer.params), de(along[clear]), rtol=1e-3)
    viewer.exhausted = "miss"   # the float64 march below counts a ray out of steps as a miss: that rule
    assert viewer.frame()
    frame = shown(viewer)
    assert np.isfinite(frame.color).all()
    centre = frame.depth[SIZE // 2 - 2:SIZE // 2 + 2, SIZE // 2 - 2:SIZE // 2 + 2]
    # 1e-4 from the surface some rays run out of their 50 steps: the float64 march of the same rays
    # (app/reference/precision.py) says which, and the image agrees with it
    c = viewer.current_scene().camera
    rays = cam.pixel_directions(c.eye, c.target, c.up, c.fov, SIZE, SIZE)[SIZE // 2 - 2:SIZE // 2 + 2,
                                                                          SIZE // 2 - 2:SIZE // 2 + 2]
    ref, _ = march_rays(np.asarray(c.eye), rays.reshape(-1, 3), viewer.params)
    ref = ref.reshape(centre.shape)
    assert np.isfinite(ref).mean() >= 0.75
    assert (np.isfinite(centre) == np.isfinite(ref)).mean() >= 0.9
    assert (centre[np.isfinite(centre)] < 1e-3).all()


def test_keys_change_parameters_and_unneeded_frames_are_skipped(open_viewer):
    viewer = open_viewer()
    press(viewer, glfw.KEY_M)
    assert viewer.method == "classic" and viewer.frame() and "classic" in viewer.title
    press(viewer, glfw.KEY_B)
    assert viewer.params.block == 5
    assert not viewer.frame()          # classic draws the same image for either block size
    press(viewer, glfw.KEY_M)
    assert viewer.frame() and "accel 5x5" in viewer.title
    assert "shadows on" in viewer.title and "(bundles)" not in viewer.title   # float: plain shadow rays
    press(viewer, glfw.KEY_H)
    assert not viewer.shadows and viewer.frame() and "shadows off" in viewer.title
    steps = [(glfw.KEY_I, "iterations", 11), (glfw.KEY_E, "alpha", 0.0015), (glfw.KEY_T, "steps", 60),
             (glfw.KEY_P, "power", 8.5)]
    for key, name, raised in steps:
        default = getattr(viewer.params, name)
        press(viewer, key)
        assert getattr(viewer.params, name) == pytest.approx(raised) and viewer.frame()
        press(viewer, key, glfw.MOD_SHIFT)
        assert getattr(viewer.params, name) == default and viewer.frame()
    viewer.on_key(glfw.KEY_I, glfw.PRESS, 0)
    viewer.on_key(glfw.KEY_I, glfw.REPEAT, 0)          # held: steps repeat
    assert viewer.params.iterations == 12
    viewer.on_key(glfw.KEY_M, glfw.PRESS, 0)
    viewer.on_key(glfw.KEY_M, glfw.REPEAT, 0)          # toggles do not
    assert viewer.method == "classic"
    for _ in range(80):
        press(viewer, glfw.KEY_I, glfw.MOD_SHIFT)
    assert viewer.params.iterations == 1               # clamped to the parameter's range
    assert "iter 1 " in (viewer.frame() and viewer.title)
    press(viewer, glfw.KEY_V)
    assert viewer.vsync is False


def test_light_keys_move_the_shadow_and_auto_orbit_animates(open_viewer):
    viewer = open_viewer()
    before = shown(viewer).color
    p0 = np.array(viewer.lights[0].position)
    press(viewer, glfw.KEY_L)
    assert np.allclose(viewer.lights[0].position, orbit(p0, viewer.nav.up, math.radians(15), 0))
    assert viewer.frame()
    assert np.abs(shown(viewer).color - before).max() > 0.05     # lit and shadowed areas changed
    press(viewer, glfw.KEY_K)
    press(viewer, glfw.KEY_L, glfw.MOD_SHIFT)
    p1 = np.array(viewer.lights[0].position)
    assert np.allclose(p1, orbit(p0, viewer.nav.up, 0, math.radians(10)))
    assert viewer.frame()
    press(viewer, glfw.KEY_O)
    for _ in range(2):
        viewer.clock.t += 0.1
        assert viewer.frame()                                     # orbiting: a new frame each time
    assert np.allclose(viewer.lights[0].position, orbit(p1, viewer.nav.up, math.radians(6), 0))
    press(viewer, glfw.KEY_O)
    viewer.clock.t += 0.1
    assert not viewer.frame()


def test_reset_key_restores_the_scene_camera(open_viewer):
    viewer = open_viewer()
    first = shown(viewer).color
    viewer.on_drag(10, -5)
    hold(viewer, glfw.KEY_W, 0.1)
    assert viewer.frame()
    press(viewer, glfw.KEY_R)
    assert np.allclose(viewer.nav.eye, load_scene("front").camera.eye)
    assert viewer.frame() and np.array_equal(shown(viewer).color, first)


def test_screenshot_key_writes_png_and_exr_without_overwriting(open_viewer, tmp_path, capsys):
    viewer = open_viewer()
    frame = shown(viewer)
    folder = tmp_path / "captures"
    folder.mkdir()
    (folder / "front-002.png").write_bytes(b"keep me")
    press(viewer, glfw.KEY_C)
    press(viewer, glfw.KEY_C)
    for stem in ("front-001", "front-003"):
        pixels, channels = read_image(folder / f"{stem}.exr")
        assert channels == ("R", "G", "B", "A", "Z", "steps")
        assert np.array_equal(pixels[..., 4], frame.depth) and np.array_equal(pixels[..., 5], frame.steps)
        png, _ = read_image(folder / f"{stem}.png")
        assert png.shape == (SIZE, SIZE, 3)
        assert scene_from_dict(json.loads((folder / f"{stem}.json").read_text())).width == SIZE
    assert (folder / "front-002.png").read_bytes() == b"keep me"
    assert "front-003.exr" in capsys.readouterr().out


def test_print_scene_key_prints_a_scene_file_that_renders_the_same_view(open_viewer, capsys):
    """A view found live (turned, moved, power and light changed) printed as a scene file and rendered
    headless with a fresh renderer gives the image on screen."""
    viewer = open_viewer()
    viewer.on_drag(-6, 4)
    hold(viewer, glfw.KEY_W, 0.1)
    press(viewer, glfw.KEY_P)
    press(viewer, glfw.KEY_L)
    assert viewer.frame()
    capsys.readouterr()
    press(viewer, glfw.KEY_J)
    scene = scene_from_dict(json.loads(capsys.readouterr().out))
    assert scene.params.power == 8.5 and (scene.width, scene.height) == (SIZE, SIZE)
    renderer = Renderer(viewer.ctx, scene.width, scene.height)
    try:
        renderer.render(scene)
        again = renderer.read()
    finally:
        renderer.release()
    live = shown(viewer)
    assert np.mean(np.abs(again.color - live.color) > 1e-3) < 0.002   # float rounding of the printed vectors


def test_hot_reload_keeps_the_last_good_program_and_uses_the_fixed_one(open_viewer, shader_copy, capsys):
    """Break the DE (an included file): at the next file poll the error names shaders/fractals/mandelbulb_de.glsl and its line, the
    old programs keep drawing; fix it as a sphere of radius 0.5: the new program draws the sphere."""
    shaders = shader_copy
    viewer = open_viewer(shader_dir=shaders)
    good = shown(viewer)
    de_glsl = shaders / "fractals" / "mandelbulb_de.glsl"
    original = de_glsl.read_text()
    anchor = "    real rPos = length(pos);"
    line = original.split("\n").index(anchor) + 1
    capsys.readouterr()
    de_glsl.write_text(original.replace(anchor, "    real rPos = length(pos) +;"))
    rendered = viewer.frames_rendered
    step_until(viewer, lambda: viewer.shader_errors, limit_s=5.0)   # a poll every POLL_INTERVAL_S
    err = capsys.readouterr().err
    assert re.search(rf"^shaders/fractals/mandelbulb_de\.glsl:{line}: .*error", err, re.M), err
    assert "SHADER ERROR" in viewer.title
    assert viewer.frames_rendered == rendered + 1                # drew again, with the old programs
    assert np.array_equal(shown(viewer).color, good.color)
    press(viewer, glfw.KEY_M)                                    # classic's programs were never built
    assert not viewer.frame() and f"shaders/fractals/mandelbulb_de.glsl:{line}:" in capsys.readouterr().err
    press(viewer, glfw.KEY_M)
    assert not viewer.frame()                                    # back to what is on screen

    de_glsl.write_text(original.replace(anchor, anchor + "\n    return rPos - 0.5;"))
    step_until(viewer, lambda: not viewer.shader_errors, limit_s=5.0)
    assert "compile again" in capsys.readouterr().err
    assert viewer.frames_rendered == rendered + 2
    frame = shown(viewer)
    c = viewer.current_scene().camera
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, SIZE, SIZE)
    b = dirs @ np.array(c.eye)
    disc = b * b - (np.dot(c.eye, c.eye) - 0.25)     # ray-sphere |eye + t dir| = 0.5
    inside, outside = disc > 0.02, disc < -0.02        # clear of the silhouette, where grazing rays
    assert inside.sum() > 100 and outside.sum() > 1000  # stop up to alpha * t early or late
    assert frame.hit[inside].all() and not frame.hit[outside].any()
    t = -b - np.sqrt(np.where(inside, disc, 0))
    assert np.allclose(frame.depth[inside], t[inside], atol=0.01)


def test_saving_the_scene_file_reloads_what_changed_in_it(open_viewer, tmp_path, capsys):
    path = tmp_path / "mine.json"
    d = load_scene("front").to_dict()
    path.write_text(json.dumps(d))
    viewer = open_viewer("--scene", str(path), scene_file=path)
    viewer.on_drag(5, 0)
    turned = viewer.nav.forward.copy()
    assert viewer.frame()
    d["params"]["power"], d["shadows"] = 6.0, False
    path.write_text(json.dumps(d))
    rendered = viewer.frames_rendered
    step_until(viewer, lambda: viewer.params.power == 6.0, limit_s=5.0)
    assert not viewer.shadows
    assert np.array_equal(viewer.nav.forward, turned)            # the camera did not change in the file
    step_until(viewer, lambda: viewer.frames_rendered > rendered)
    d["camera"]["eye"] = [0, -3.0, 0.5]
    path.write_text(json.dumps(d))
    step_until(viewer, lambda: np.allclose(viewer.nav.eye, [0, -3.0, 0.5]))
    path.write_text("{ not json")
    step_until(viewer, lambda: "not readable JSON" in capsys.readouterr().err)
    assert viewer.params.power == 6.0


def test_resizing_renders_at_the_framebuffer_size(open_viewer):
    viewer = open_viewer()
    glfw.set_window_size(viewer.window, 96, 48)
    step_until(viewer, lambda: viewer.framebuffer_size == tuple(glfw.get_framebuffer_size(viewer.window))
               and viewer.renderer.width == 96)
    assert shown(viewer).color.shape == (48, 96, 4)
    assert viewer.current_scene().width == 96 and viewer.current_scene().height == 48


def test_an_idle_window_renders_no_frames(open_viewer):
    """A second of the real loop with no input and no file change: no render, no buffer swap, and the
    loop slept (about one wake-up per file poll)."""
    viewer = open_viewer()
    started = time.monotonic()
    while time.monotonic() - started < 0.3:   # the window's first Expose: shown again, not rendered
        viewer.step()
    rendered, presents = viewer.frames_rendered, viewer.presents
    started, wakeups = time.monotonic(), 0
    while time.monotonic() - started < 1.0:
        assert not viewer.step()
        wakeups += 1
    assert (viewer.frames_rendered, viewer.presents) == (rendered, presents)
    assert wakeups <= 1.0 / POLL_INTERVAL_S + 2


def test_view_command_runs_until_escape(window_gl, monkeypatch):
    """`mandelbulb view` end to end: the loop runs and Esc ends it with exit status 0."""
    steps = []
    original = Viewer.step

    def step(self):
        steps.append(original(self))
        self.on_key(glfw.KEY_ESCAPE, glfw.PRESS, 0)
        return steps[-1]

    monkeypatch.setattr(Viewer, "step", step)
    assert cli.main(["view", "--width", str(SIZE), "--height", str(SIZE), "--no-vsync"]) == 0
    assert len(steps) == 1


def run_view(env):
    return subprocess.run([sys.executable, "-m", "app", "view", "--width", "64", "--height", "64"],
                          cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT), **env},
                          capture_output=True, text=True, timeout=60)


def test_without_a_display_one_sentence_suggests_render():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    result = subprocess.run([sys.executable, "-m", "app", "view"], cwd=ROOT,
                            env={**env, "PYTHONPATH": str(ROOT)}, capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mandelbulb: error: cannot open a window: no display")
    assert "mandelbulb render" in lines[0]


def test_without_opengl_4_3_one_sentence_suggests_render(display):
    result = run_view({"MESA_GL_VERSION_OVERRIDE": "3.3"})   # Mesa then offers at most 3.3 core
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "OpenGL 4.3" in lines[0] and "mandelbulb render" in lines[0], result.stderr


def test_readme_lists_the_bindings_table():
    assert bindings_markdown() in (ROOT / "README.md").read_text()
