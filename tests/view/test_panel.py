"""The on-screen panel (app/view/panel.py, Dear ImGui) in a real window under Xvfb, driven by synthetic
events through the viewer's handlers: the same path glfw's callbacks take."""

import ctypes

import imgui_bundle  # noqa: F401  (before glfw: the window and the panel share imgui-bundle's libglfw)
import time

import glfw
import numpy as np
import pytest

from app.model.params import PARAMETERS
from app.view.bindings import BINDINGS
from test_viewer import display, open_viewer, press, shown, window_gl  # noqa: F401  (fixtures)

WIDTH, HEIGHT = 480, 360


@pytest.fixture
def viewer(open_viewer):  # noqa: F811
    v = open_viewer("--width", str(WIDTH), "--height", str(HEIGHT))
    v.on_cursor_enter(1)
    v.frame()
    return v


def centre(rect, fx=0.5):
    x0, y0, x1, y1 = rect
    return x0 + fx * (x1 - x0), (y0 + y1) / 2


def settle(viewer):
    """Frames until ImGui has taken every queued event (it takes one press or release per frame)."""
    for _ in range(40):
        if not viewer.panel.pending:
            return
        viewer.frame()
    raise AssertionError("the panel keeps asking for frames")


def click(viewer, label, fx=0.5, clicks=1):
    """Move the mouse onto the panel item `label` (fx: where along its width) and click there."""
    x, y = centre(viewer.panel.item_rects[label], fx)
    viewer.on_cursor(x, y)
    viewer.frame()
    for _ in range(clicks):
        viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
        viewer.frame()
        viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
        viewer.frame()
    settle(viewer)


def x_key(viewer, keysym, down):
    """A real key event from the X server (XTest), for the modifier state that ImGui's GLFW backend
    reads from GLFW itself (glfwGetKey) rather than from the event; waits until GLFW has it."""
    x11, xtst = ctypes.CDLL("libX11.so.6"), ctypes.CDLL("libXtst.so.6")
    x11.XKeysymToKeycode.restype = ctypes.c_ubyte
    x11.XKeysymToKeycode.argtypes = [ctypes.c_void_p, ctypes.c_ulong]
    xtst.XTestFakeKeyEvent.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_ulong]
    x11.XFlush.argtypes = [ctypes.c_void_p]
    display = glfw.get_x11_display()
    xtst.XTestFakeKeyEvent(display, x11.XKeysymToKeycode(display, keysym), int(down), 0)
    x11.XFlush(display)
    deadline = time.monotonic() + 2
    while (glfw.get_key(viewer.window, glfw.KEY_LEFT_CONTROL) == glfw.PRESS) != down:
        assert time.monotonic() < deadline, "the X server did not deliver the key"
        glfw.wait_events_timeout(0.01)


XK_CONTROL_L = 0xFFE3


def image_as_shown(viewer):
    """The rendered image as 8-bit RGB, as the window shows it without the panel."""
    return np.clip(np.round(shown(viewer).color[..., :3] * 255), 0, 255).astype(int)


def test_the_panel_is_drawn_over_the_image_and_tab_hides_it(viewer):
    """Inside the panel's rectangle the window shows the panel, elsewhere exactly the image; tab
    hides it (the window is then the image everywhere) and shows it again."""
    x0, y0, x1, y1 = (int(v) for v in viewer.panel.item_rects["shadows"])
    window = viewer.window_pixels().astype(int)
    image = image_as_shown(viewer)
    assert np.abs(window[y0:y1, x0:x1] - image[y0:y1, x0:x1]).max() > 60      # the checkbox is drawn
    assert np.abs(window[:, -60:] - image[:, -60:]).max() <= 1               # right of the panel: the image
    press(viewer, glfw.KEY_TAB)
    assert not viewer.panel.visible
    assert np.abs(viewer.window_pixels().astype(int) - image).max() <= 1
    press(viewer, glfw.KEY_TAB)
    assert np.abs(viewer.window_pixels().astype(int)[y0:y1, x0:x1] - image[y0:y1, x0:x1]).max() > 60


def test_sliders_come_from_the_parameter_declaration_and_keep_to_its_ranges(viewer):
    """One slider per parameter of app/model/params.py (block: a choice of 3x3 / 5x5); a click at a slider's
    left end sets the parameter's lower bound, at its right end the upper (alpha's is logarithmic)."""
    rects = viewer.panel.item_rects
    assert {name for name in PARAMETERS if name != "block"} <= rects.keys()
    assert {"block3", "block5", "method", "shadows", "speed", "fov", "roll", "keys"} <= rects.keys()
    rendered = viewer.frames_rendered
    click(viewer, "iterations", fx=0.01)
    assert viewer.params.iterations == PARAMETERS["iterations"].low
    click(viewer, "alpha", fx=0.99)
    assert viewer.params.alpha == pytest.approx(PARAMETERS["alpha"].high)
    assert viewer.frames_rendered >= rendered + 2                             # each change was drawn
    assert "iter 1 " in viewer.title and "alpha 0.1 " in viewer.title
    click(viewer, "alpha", fx=0.5)                                            # log scale: the middle is
    low, high = PARAMETERS["alpha"].low, PARAMETERS["alpha"].high             # the geometric mean
    assert np.log(viewer.params.alpha / low) / np.log(high / low) == pytest.approx(0.5, abs=0.05)


def test_checkbox_radio_and_method_choice_change_the_render(viewer):
    click(viewer, "shadows")
    assert viewer.shadows is False
    click(viewer, "block5")
    assert viewer.params.block == 5
    viewer.frame()
    assert "accel 5x5" in viewer.title and "shadows off" in viewer.title


def test_typing_a_value_goes_to_the_panel_and_not_to_the_flight_keys(viewer):
    """ctrl+click on a slider lets one type its value: meanwhile w does not fly and p does not step the
    power; enter applies the typed value, and the keys act again."""
    eye = viewer.nav.eye.copy()
    x, y = centre(viewer.panel.item_rects["power"])
    glfw.set_cursor_pos(viewer.window, x, y)       # X sends keys to the window under the pointer
    x_key(viewer, XK_CONTROL_L, True)              # a real key press: ImGui asks GLFW for ctrl's state
    click(viewer, "power")
    x_key(viewer, XK_CONTROL_L, False)
    settle(viewer)
    assert viewer.panel.wants_keyboard
    press(viewer, glfw.KEY_W)
    press(viewer, glfw.KEY_P)
    assert not viewer.held and viewer.params.power == 8.0
    for ch in "5.5":
        viewer.on_char(ord(ch))
    press(viewer, glfw.KEY_ENTER)
    settle(viewer)
    assert viewer.params.power == 5.5 and not viewer.panel.wants_keyboard
    assert np.array_equal(viewer.nav.eye, eye)
    press(viewer, glfw.KEY_P)
    assert viewer.params.power == 6.0


def test_mouse_on_the_panel_is_the_panel_s(viewer):
    """A drag that starts on the panel turns nothing and the wheel over it leaves the speed; off the
    panel both act on the view."""
    forward, speed = viewer.nav.forward.copy(), viewer.nav.speed
    x, y = centre(viewer.panel.item_rects["shadows"], 0.9)
    viewer.on_cursor(x, y)
    viewer.frame()
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    viewer.on_cursor(x + 30, y + 10)
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    viewer.on_scroll(0, 1)
    assert np.array_equal(viewer.nav.forward, forward) and viewer.nav.speed == speed
    viewer.on_cursor(WIDTH - 20, HEIGHT - 20)
    settle(viewer)
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    viewer.on_cursor(WIDTH - 10, HEIGHT - 20)
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    viewer.on_scroll(0, 1)
    assert not np.array_equal(viewer.nav.forward, forward) and viewer.nav.speed == pytest.approx(1.25 * speed)


def test_help_overlay_lists_every_binding(viewer):
    """The keys button or shift+f1 shows the key table over the image (one row per action of BINDINGS)."""
    assert not viewer.panel.help and "help" not in viewer.panel.item_rects
    click(viewer, "keys")
    assert viewer.panel.help and "help" in viewer.panel.item_rects
    assert [action for _, action, _ in viewer.panel.bindings] == list(dict.fromkeys(a for a, _ in BINDINGS.values()))
    x0, y0, x1, y1 = (int(v) for v in viewer.panel.item_rects["help"])
    assert x1 == WIDTH - 8 and x0 > 0                                         # top right, over the image
    window, image = viewer.window_pixels().astype(int), image_as_shown(viewer)
    assert np.abs(window[y0:y1, x0:x1] - image[y0:y1, x0:x1]).mean() > 10
    press(viewer, glfw.KEY_F1, glfw.MOD_SHIFT)
    viewer.frame()
    assert not viewer.panel.help and "help" not in viewer.panel.item_rects
    press(viewer, glfw.KEY_F1, glfw.MOD_SHIFT)
    assert viewer.panel.help


def test_window_capture_saves_what_the_window_shows(viewer, tmp_path):
    """shift+c writes the window with the panel as a PNG, never over an existing file."""
    from app.output.images import read_image

    folder = tmp_path / "captures"
    folder.mkdir()
    (folder / "front-window-001.png").write_bytes(b"keep me")
    shown_at_capture = []
    read_window = viewer.window_pixels

    def recording():
        shown_at_capture.append(read_window())
        return shown_at_capture[-1]

    viewer.window_pixels = recording     # the window as the capture read it (ImGui may redraw it after)
    press(viewer, glfw.KEY_C, glfw.MOD_SHIFT)
    png, _ = read_image(folder / "front-window-002.png")
    assert png.shape == (HEIGHT, WIDTH, 3) and len(shown_at_capture) == 1
    assert np.abs(np.round(png * 255).astype(int) - shown_at_capture[0].astype(int)).max() <= 1
    later = read_window().astype(int)    # and that is the window: the bulb and the panel are there
    assert np.mean(np.abs(later - shown_at_capture[0].astype(int)).max(axis=-1) > 1) < 0.05
    assert (folder / "front-window-001.png").read_bytes() == b"keep me"
