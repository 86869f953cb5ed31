"""The viewer's on-screen panel: Dear ImGui through imgui-bundle, drawn over the image.

imgui-bundle, not pyimgui: both install from PyPI on Python 3.11 (pyimgui 2.0.0 of 2023 wraps
ImGui 1.82; imgui-bundle is maintained and wraps the current ImGui), but only imgui-bundle ships
ImGui's own C++ backends, imgui_impl_glfw and imgui_impl_opengl3. Those draw with whatever GL
context is current (here the window's 4.3 core context that moderngl uses) and save and restore
the GL state they touch, so the panel needs neither PyOpenGL nor a renderer of ours. imgui-bundle
carries its own libglfw and points pyGLFW at it, so that both drive the same GLFW: this module
must therefore be imported before `glfw` (app/view/window.py does), which `Panel` checks.

The panel is immediate mode: `build(view)` lays out the widgets for one frame from the viewer's
state and writes what the user changed back into it; `render()` draws the result into the current
framebuffer. It reads and writes these attributes of `view` (an app.viewer.Viewer):

    read:  name, method, shadows, params, lights, nav (speed, fov, roll, eye), fps, timings_ms,
           camera_de(), de_source, zoom_depth(), float32_limit(), resolution_text(), shader_errors
    write: method, shadows, params, lights, nav.speed, nav.fov, nav.roll, flight.enabled,
           flight.target_ms

The parameter sliders are generated from `params.PARAMETERS` (range, kind, meaning), as the
README's parameter table is. Input reaches ImGui only through the `on_*` methods, which the
viewer's glfw callbacks call first; `wants_mouse` / `wants_keyboard` say when ImGui uses it.
"""

from __future__ import annotations

import ctypes
import dataclasses
import math
import os

import imgui_bundle  # noqa: F401  (first: sets PYGLFW_LIBRARY to imgui-bundle's libglfw)
from imgui_bundle import imgui

import glfw  # noqa: E402

from app.view.navigation import FOV_RANGE, SPEED_RANGE
from app.model.params import BLOCK_SIZES, METHODS, PARAMETERS, Light

#: frames drawn after an input event: a click reaches a widget over three frames (hover, press,
#: release), and ImGui takes at most one button change per frame, so a burst of events adds up
FRAMES_AFTER_INPUT = 3
MAX_PENDING_FRAMES = 30
#: a slider whose range spans this factor or more is logarithmic (alpha's 1e-6 .. 0.1, steps' 1 .. 1000)
LOG_SLIDER_RATIO = 100.0
PANEL_WIDTH = 360.0   # pixels; the window grows downwards with its content
HELP_WIDTH = 520.0
WARNING = (1.0, 0.55, 0.3, 1.0)
TARGET_MS_RANGE = (2.0, 100.0)


def _forward(callback: str):
    """A Panel event handler that notes the input and hands it to imgui.backends.CALLBACK."""
    def handler(self, *args) -> None:
        self._input()
        getattr(imgui.backends, callback)(self._address, *args)
    handler.__name__ = callback
    return handler


class PanelError(RuntimeError):
    """The panel cannot start; str() is one sentence for the user."""


def _same_glfw_library() -> bool:
    """Whether pyGLFW loaded the libglfw that imgui-bundle's backend is linked against."""
    wanted = os.environ.get("PYGLFW_LIBRARY", "")
    loaded = getattr(getattr(glfw, "_glfw", None), "_name", "")
    return bool(wanted) and os.path.realpath(wanted) == os.path.realpath(loaded)


class Panel:
    def __init__(self, window, bindings: list[tuple[list[str], str, str]]):
        """window: the glfw window whose GL context is current; bindings: (keys, action, text) rows
        of the help overlay (the viewer's BINDINGS, grouped)."""
        if not _same_glfw_library():
            raise PanelError("the panel's GLFW (imgui-bundle's) is not the window's: import app.panel "
                             "before glfw")
        self.bindings = bindings
        self.context = imgui.create_context()
        io = imgui.get_io()
        io.set_ini_filename(None)   # no imgui.ini written into the working directory
        io.config_flags &= ~imgui.ConfigFlags_.nav_enable_keyboard.value   # keys fly, they do not browse
        self._address = ctypes.cast(window, ctypes.c_void_p).value
        # callbacks not installed: the viewer forwards every event (tests drive the same path)
        imgui.backends.glfw_init_for_opengl(self._address, False)
        imgui.backends.opengl3_init("#version 430")
        self.visible = True
        self.help = False
        self.pending = FRAMES_AFTER_INPUT   # frames still to draw for ImGui to settle
        self.item_rects: dict[str, tuple[float, float, float, float]] = {}   # label -> x0, y0, x1, y1
        self._open = True

    def close(self) -> None:
        if self._open:
            imgui.set_current_context(self.context)
            imgui.backends.opengl3_shutdown()
            imgui.backends.glfw_shutdown()
            imgui.destroy_context(self.context)
            self._open = False

    # -- input: called by the viewer's glfw callbacks, before it acts on them ----------------------
    def _input(self):
        imgui.set_current_context(self.context)
        self.pending = min(max(self.pending + 1, FRAMES_AFTER_INPUT), MAX_PENDING_FRAMES)

    # glfw's events, forwarded to ImGui's GLFW backend (the arguments as glfw passes them)
    on_key = _forward("glfw_key_callback")                  # key, scancode, action, mods
    on_char = _forward("glfw_char_callback")                # codepoint
    on_mouse_button = _forward("glfw_mouse_button_callback")   # button, action, mods
    on_cursor = _forward("glfw_cursor_pos_callback")        # x, y
    on_cursor_enter = _forward("glfw_cursor_enter_callback")   # entered
    on_scroll = _forward("glfw_scroll_callback")            # dx, dy
    on_focus = _forward("glfw_window_focus_callback")       # focused

    @property
    def wants_mouse(self) -> bool:
        """The mouse is over the panel or a widget holds it (as of the last frame)."""
        return self.visible and imgui.get_io().want_capture_mouse

    @property
    def wants_keyboard(self) -> bool:
        """A widget takes typed text (a slider's value being typed in)."""
        return self.visible and imgui.get_io().want_capture_keyboard

    @property
    def active(self) -> bool:
        """A widget is being dragged or edited (the viewer treats that as motion)."""
        return self.visible and self._open and imgui.is_any_item_active()

    # -- one frame ---------------------------------------------------------------------------------
    def build(self, view) -> None:
        """Lay out this frame's widgets from `view` and apply what the user changed to it."""
        imgui.set_current_context(self.context)
        self.pending = max(self.pending - 1, 0)
        imgui.backends.opengl3_new_frame()
        imgui.backends.glfw_new_frame()
        imgui.new_frame()
        self.item_rects = {}
        imgui.set_next_window_pos((8, 8), imgui.Cond_.first_use_ever.value)
        imgui.set_next_window_size((PANEL_WIDTH, 0), imgui.Cond_.always.value)
        imgui.set_next_window_bg_alpha(0.85)
        flags = imgui.WindowFlags_.no_focus_on_appearing.value
        expanded, _ = imgui.begin(f"mandelbulb {view.name}", None, flags)
        if expanded:
            if self._record("keys", imgui.button("keys (shift+f1)")):
                self.help = not self.help
            imgui.same_line()
            imgui.text_disabled("tab hides the panel")
            imgui.push_item_width(-150)   # labels get the right 150 px
            self._status(view)
            self._render_settings(view)
            self._camera(view)
            self._lights(view)
            self._flight(view)
            imgui.pop_item_width()
        imgui.end()
        if self.help:
            self._help_overlay()
        imgui.render()

    def render(self) -> None:
        """Draw the frame built by `build` into the current framebuffer."""
        imgui.set_current_context(self.context)
        imgui.backends.opengl3_render_draw_data(imgui.get_draw_data())

    # -- sections ----------------------------------------------------------------------------------
    def _record(self, label: str, result, framed: bool = False):
        """Remember the last item's rectangle under `label` (tests click there); passes `result` on.
        framed: the item is a frame (slider, combo) with its label to the right, left out."""
        lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        x1 = lo.x + imgui.calc_item_width() if framed else hi.x
        self.item_rects[label] = (lo.x, lo.y, x1, hi.y)
        return result

    @staticmethod
    def _tooltip(text: str) -> None:
        if imgui.is_item_hovered():
            imgui.set_tooltip(text)

    def _status(self, view) -> None:
        fps, t = view.fps, view.timings_ms
        imgui.text((f"{fps:.1f} fps" if fps else "- fps") + (f"   GPU {sum(t.values()):.2f} ms" if t else ""))
        if t:
            imgui.text("  ".join(f"{k} {v:.2f}" for k, v in t.items()))
            self._tooltip("GPU ms of each pass of the last render (timer queries)")
        imgui.text(view.resolution_text())
        d = view.camera_de()
        imgui.text(f"DE at the camera {d:.4g} ({view.de_source})")
        if d <= 0:
            imgui.text_colored(WARNING, "inside the set: press r")
        limit = view.float32_limit()
        imgui.text(f"zoom depth x{view.zoom_depth():.3g}   float32 limit DE {limit:.2g}")
        self._tooltip("zoom depth: how much larger the nearby surface looks than from the scene's camera "
                      "(ratio of the DEs at the two eyes x ratio of tan(fov/2)); the limit: nearer than "
                      "this to the surface, a pixel is smaller than float32's depth noise (app/reference/precision.py)")
        if view.renderer.precision == "double":   # app/gpu/precision_choice.py
            from app.gpu.precision_choice import resolution_limit
            imgui.text(f"precision double, limit DE {resolution_limit(view.current_scene(), 'double'):.2g}")
        elif 0 < d < limit:
            imgui.text_colored(WARNING, "float32 may run out at this zoom")
        for line in view.shader_errors[:3]:
            imgui.text_colored(WARNING, line)

    def _render_settings(self, view) -> None:
        if not imgui.collapsing_header("render", imgui.TreeNodeFlags_.default_open.value):
            return
        changed, index = imgui.combo("method", METHODS.index(view.method), list(METHODS))
        if self._record("method", changed, framed=True):
            view.method = METHODS[index]
        if self._record("shadows", imgui.checkbox("shadows", view.shadows)[0]):
            view.shadows = not view.shadows
        values = {}
        for spec in PARAMETERS.values():
            value = getattr(view.params, spec.name)
            if spec.name == "block":   # only 3 and 5 are valid: a choice, not a slider
                for i, size in enumerate(BLOCK_SIZES):
                    if i:
                        imgui.same_line()
                    if self._record(f"block{size}", imgui.radio_button(f"{size}x{size}", value == size)):
                        values["block"] = size
                imgui.same_line()
                imgui.text("block")
                self._tooltip(spec.meaning)
                continue
            flags, fmt = imgui.SliderFlags_.always_clamp.value, "%.4g"
            if spec.low > 0 and spec.high / spec.low >= LOG_SLIDER_RATIO:
                flags |= imgui.SliderFlags_.logarithmic.value
                # ImGui's log scale starts at 10^-(decimals of the format): show down to the lower bound
                fmt = f"%.{max(3, math.ceil(-math.log10(spec.low)))}f"
            if spec.kind is int:
                changed, new = imgui.slider_int(spec.name, int(value), int(spec.low), int(spec.high),
                                                flags=flags)
            else:
                changed, new = imgui.slider_float(spec.name, float(value), spec.low, spec.high,
                                                  format=fmt, flags=flags)
            if self._record(spec.name, changed, framed=True):
                values[spec.name] = spec.check(min(max(spec.kind(new), spec.low), spec.high))
            self._tooltip(f"{spec.meaning} [{spec.thesis_name}; {spec.low} .. {spec.high}]")
        if values:
            view.params = dataclasses.replace(view.params, **values)

    def _camera(self, view) -> None:
        if not imgui.collapsing_header("camera", imgui.TreeNodeFlags_.default_open.value):
            return
        nav = view.nav
        imgui.text("eye " + ", ".join(f"{x:.6g}" for x in nav.eye))
        flags = imgui.SliderFlags_.always_clamp.value
        changed, speed = imgui.slider_float("speed", nav.speed, *SPEED_RANGE, format="%.3g",
                                            flags=flags | imgui.SliderFlags_.logarithmic.value)
        if self._record("speed", changed, framed=True):
            nav.speed = min(max(speed, SPEED_RANGE[0]), SPEED_RANGE[1])
        self._tooltip("Eq. 5.3's translationSpeed: the fraction of DE(camera) flown per second (wheel)")
        changed, fov = imgui.slider_float("fov (deg)", nav.fov, *FOV_RANGE, format="%.3g", flags=flags)
        if self._record("fov", changed, framed=True):
            nav.fov = min(max(fov, FOV_RANGE[0]), FOV_RANGE[1])
        changed, roll = imgui.slider_float("roll (deg)", math.degrees(nav.roll), -180.0, 180.0,
                                           format="%.0f", flags=flags)
        if self._record("roll", changed, framed=True):
            nav.roll = math.radians(roll)

    def _lights(self, view) -> None:
        if not imgui.collapsing_header("lights (positions)"):
            return
        for i, light in enumerate(view.lights):
            label = f"light {i + 1}" + (" (shadow)" if i == 0 else "")
            changed, position = imgui.drag_float3(label, list(light.position), 0.02, format="%.2f")
            if self._record(f"light{i + 1}", changed, framed=True) and all(math.isfinite(x) for x in position):
                view.lights[i] = Light(tuple(float(x) for x in position), light.color)

    def _flight(self, view) -> None:
        if not imgui.collapsing_header("flight"):
            return
        flight = view.flight
        changed, on = imgui.checkbox("reduce resolution while moving", flight.enabled)
        if self._record("reduce", changed):
            flight.enabled = on
        changed, target = imgui.slider_float("target ms", flight.target_ms, *TARGET_MS_RANGE,
                                             format="%.1f", flags=imgui.SliderFlags_.always_clamp.value)
        if self._record("target", changed, framed=True):
            flight.target_ms = min(max(target, TARGET_MS_RANGE[0]), TARGET_MS_RANGE[1])
        self._tooltip("while moving, the render scale is chosen so that a frame's GPU time stays "
                      "under this")

    def _help_overlay(self) -> None:
        size = imgui.get_io().display_size
        imgui.set_next_window_pos((size.x - 8, 8), imgui.Cond_.always.value, (1.0, 0.0))
        imgui.set_next_window_size((min(HELP_WIDTH, size.x - 16), size.y - 16), imgui.Cond_.always.value)
        imgui.set_next_window_bg_alpha(0.85)
        flags = imgui.WindowFlags_.no_focus_on_appearing.value | imgui.WindowFlags_.no_collapse.value
        _, still_open = imgui.begin("keys (shift+f1 hides; wheel scrolls)", True, flags)
        if imgui.begin_table("bindings", 2, imgui.TableFlags_.row_bg.value):
            imgui.table_setup_column("key", imgui.TableColumnFlags_.width_fixed.value)
            imgui.table_setup_column("what it does", imgui.TableColumnFlags_.width_stretch.value)
            for keys, action, text in self.bindings:
                imgui.table_next_row()
                imgui.table_next_column()
                imgui.text(", ".join(keys))
                imgui.table_next_column()
                imgui.text_wrapped(text)
            imgui.end_table()
        pos, size = imgui.get_window_pos(), imgui.get_window_size()
        self.item_rects["help"] = (pos.x, pos.y, pos.x + size.x, pos.y + size.y)
        imgui.end()
        if still_open is False:
            self.help = False
