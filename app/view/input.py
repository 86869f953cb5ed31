"""The viewer's input: glfw events (keys, mouse, wheel, window) turned into actions through
`BINDINGS`, the actions themselves, and the held motions advanced to the clock."""

from __future__ import annotations

import dataclasses

from app.model.look import toggled_look
from app.model.params import PARAMETERS, Light
from app.view.bindings import AUTO_ORBIT_RATE, BINDINGS, LIGHT_AZIMUTH_STEP, LIGHT_ELEVATION_STEP, MAX_FRAME_TIME, \
    MOTIONS, PARAM_STEPS, ROLL_RATE, ROLLS, WHEEL_FACTOR, ZOOM_FACTOR, bindings_markdown, key_name
from app.view.navigation import Navigator, orbit
from app.view.window import glfw


class Input:
    """Viewer's part: event handlers (what glfw calls and what tests call) and actions."""

    def on_key(self, key: int, action: int, mods: int = 0, scancode: int = 0) -> None:
        if self.panel:
            self.panel.on_key(key, scancode, action, mods)
            if action != glfw.RELEASE and self.panel.wants_keyboard:   # typed into a widget
                return
        name = key_name(key, mods)
        bound = BINDINGS.get(name) or BINDINGS.get(key_name(key))   # shift+w still flies
        if bound is None:
            return
        act = bound[0]
        if act in MOTIONS or act in ROLLS:
            if action == glfw.REPEAT:
                return
            self._advance(self.clock())   # integrate the motion so far before the held keys change
            if action == glfw.PRESS:
                self.held[key] = act
            else:
                self.held.pop(key, None)
        else:   # steps (+/- and light moves) repeat while the key is held, toggles do not
            repeats = act[-1] in "+-" or act.startswith("light-")
            if action == glfw.PRESS or (action == glfw.REPEAT and repeats):
                self.perform(act)

    def on_char(self, codepoint: int) -> None:
        if self.panel:
            self.panel.on_char(codepoint)

    def on_cursor_enter(self, entered: int) -> None:
        if self.panel:
            self.panel.on_cursor_enter(entered)

    def on_mouse_button(self, button: int, action: int, mods: int = 0) -> None:
        if self.panel:
            self.panel.on_mouse_button(button, action, mods)
        if BINDINGS.get(f"mouse{button + 1}", ("",))[0] == "rotate":
            if action == glfw.PRESS and self.panel and self.panel.wants_mouse:
                return   # a click on the panel is the panel's
            self.dragging = action == glfw.PRESS
            self._cursor = glfw.get_cursor_pos(self.window)

    def on_cursor(self, x: float, y: float) -> None:
        if self.panel:
            self.panel.on_cursor(x, y)
        if self.dragging:
            self.on_drag(x - self._cursor[0], y - self._cursor[1])
        self._cursor = (x, y)

    def on_drag(self, dx: float, dy: float) -> None:
        """A drag of (dx, dy) window pixels, y down."""
        self.nav.drag(dx, dy, glfw.get_window_size(self.window)[1])

    def on_scroll(self, dx: float, dy: float) -> None:
        if self.panel:
            self.panel.on_scroll(dx, dy)
            if self.panel.wants_mouse:
                return
        if BINDINGS["wheel"][0] == "speed":
            self.nav.scale_speed(WHEEL_FACTOR ** dy)
            self._update_title()

    def on_framebuffer_size(self, width: int, height: int) -> None:
        self.framebuffer_size = (width, height)
        if width > 0 and height > 0:   # 0 x 0 while minimised: keep the targets, draw nothing
            self.renderer.resize(width, height)

    def on_refresh(self) -> None:
        self._needs_present = True   # the window was exposed: show the last image again, no new render

    def on_focus(self, focused: int) -> None:
        if self.panel:
            self.panel.on_focus(focused)
        if not focused:   # key releases are not delivered to an unfocused window: stop flying
            self._advance(self.clock())
            self.held.clear()
            self.dragging = False

    def perform(self, action: str) -> None:
        name = action.rstrip("+-")
        if name in PARAM_STEPS:
            self._step_parameter(name, +1 if action.endswith("+") else -1)
        elif action.startswith("light-"):
            az = {"light-orbit+": LIGHT_AZIMUTH_STEP, "light-orbit-": -LIGHT_AZIMUTH_STEP}.get(action, 0.0)
            el = {"light-raise": LIGHT_ELEVATION_STEP, "light-lower": -LIGHT_ELEVATION_STEP}.get(action, 0.0)
            self._move_light(az, el)
        elif name == "zoom":
            self.nav.zoom(ZOOM_FACTOR if action.endswith("+") else 1.0 / ZOOM_FACTOR)
        elif action == "auto-orbit":
            self._advance(self.clock())
            self.auto_orbit = not self.auto_orbit
        elif action == "method":
            self.method = "classic" if self.method == "accel" else "accel"
        elif action == "block":
            self.params = dataclasses.replace(self.params, block=5 if self.params.block == 3 else 3)
        elif action == "shadows":
            self.shadows = not self.shadows
        elif action == "look":
            self.look = toggled_look(self.look)
        elif action == "reset":
            self.nav = Navigator.from_camera(self.home, speed=self.nav.speed)
        elif action == "vsync":
            self.vsync = not self.vsync
            glfw.swap_interval(int(self.vsync))
        elif action == "capture":
            self.capture()
        elif action == "keyframe":
            self.add_keyframe()
        elif action == "play-path":
            self.play_path()
        elif action == "capture-window":
            self.capture_window()
        elif action == "panel" and self.panel:
            self.panel.visible = not self.panel.visible
            self._needs_present = True
        elif action == "help-overlay" and self.panel:
            self.panel.help = not self.panel.help
            self.panel.pending = max(self.panel.pending, 1)
        elif action == "print-scene":
            print(self.current_scene().to_json(), end="", flush=True)
        elif action == "help":
            print(bindings_markdown(), flush=True)
        elif action == "quit":
            glfw.set_window_should_close(self.window, True)
        self._update_title()

    def _step_parameter(self, name: str, sign: int) -> None:
        spec = PARAMETERS[name]
        op, amount = PARAM_STEPS[name]
        value = getattr(self.params, name)
        value = value * amount ** sign if op == "mul" else value + sign * amount
        value = min(max(value, spec.low), spec.high)
        if op == "mul":   # x1.5 then /1.5 lands back on the same number
            value = float(f"{value:.3g}")
        self.params = dataclasses.replace(self.params, **{name: spec.kind(value)})

    def _move_light(self, azimuth: float, elevation: float) -> None:
        light = self.lights[0]
        self.lights[0] = Light(tuple(orbit(light.position, self.nav.up, azimuth, elevation)), light.color)

    def _advance(self, now: float) -> None:
        """Apply the motion of held keys and the light's auto-orbit over the time since the last call."""
        dt = min(max(now - self._last_tick, 0.0), MAX_FRAME_TIME)
        self._last_tick = now
        if dt == 0.0:
            return
        if self.held:
            actions = set(self.held.values())   # w and up together fly forward once, not twice
            moves = [MOTIONS[a] for a in actions if a in MOTIONS]
            if moves:
                forward, right, up = (sum(axis) for axis in zip(*moves))
                self.nav.move(forward, right, dt, self.de_at, up=up,
                              min_de=self.deep.min_de(self.params, self.fractal))
            roll = sum(ROLLS[a] for a in actions if a in ROLLS)
            if roll:
                self.nav.roll_by(roll * ROLL_RATE * dt)
        if self.auto_orbit:
            self._move_light(AUTO_ORBIT_RATE * dt, 0.0)
        if self.playback:
            self._show_path(now)
