"""`mandelbulb view`: a live window on a scene: fly (thesis section 5.4), change parameters, hot-reload shaders.

The window only turns glfw events into actions (`BINDINGS`, one table, app/view/bindings.py); actions change the
view state (a `navigation.Navigator` and the scene's lights, parameters, method and shadows). A frame
is rendered only when the scene that would be drawn differs from the one last drawn, or a shader or
the scene file changed: an idle window sleeps in `glfw.wait_events_timeout` and costs no GPU work.
Every POLL_INTERVAL_S the loop compares the stamps of all files under the shader folder and of the
scene file (glslViewer's model): a change recompiles the affected programs on this (the render)
thread through `Renderer.reload_changed`, which keeps the last good program when a file is broken.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from app.view.window import PANEL_IMPORT_ERROR, glfw, no_gl_sentence, open_window   # first: loads glfw

import moderngl  # noqa: E402
import numpy as np  # noqa: E402

from app import flags  # noqa: E402
from app.errors import UserError  # noqa: E402
from app.gpu.context import REQUIRED_GL, describe  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402
from app.gpu.shaders import SHADER_DIR, ShaderError, load  # noqa: E402
from app.model.params import SCENE_DIR, Light, Scene  # noqa: E402
from app.view.bindings import POLL_INTERVAL_S, grouped_bindings  # noqa: E402
from app.view.captures import Captures  # noqa: E402
from app.view.deep_zoom import DeepZoomState  # noqa: E402
from app.view.flight import DEFAULT_TARGET_MS, Flight, Upscaler  # noqa: E402
from app.view.hot_reload import HotReload  # noqa: E402
from app.view.input import Input  # noqa: E402
from app.view.navigation import Navigator  # noqa: E402
from app.view.progressive import DEFAULT_REFINE, Refiner, Refining, refine_samples  # noqa: E402
from app.view.status import Status, de_sources  # noqa: E402


def scene_file_path(name_or_path: str) -> Path:
    """The file `params.load_scene` reads for --scene (a built-in name means app/model/scenes/NAME.json)."""
    path = Path(name_or_path)
    return SCENE_DIR / f"{name_or_path}.json" if not path.suffix and not path.exists() else path


class Viewer(Input, Status, HotReload, Captures, Refining):
    """One window, one renderer. The handlers (`on_key`, `on_drag`, ...) are what glfw calls and what
    tests call; `frame()` draws if anything changed and says whether it did."""

    def __init__(self, scene: Scene, *, scene_file: Path | None = None, shader_dir: Path = SHADER_DIR,
                 captures_dir: Path = Path("captures"), vsync: bool = True, clock=time.perf_counter,
                 path_file: Path | None = None, target_ms: float = DEFAULT_TARGET_MS, refine: int = 1,
                 precision: str = "float"):
        self.clock = clock   # seconds; the frame time of Eq. 5.3 is measured with it (tests freeze it)
        self.shader_dir, self.captures_dir = Path(shader_dir), Path(captures_dir)
        self.name, self.description, self.fractal = scene.name, scene.description, scene.fractal
        self.home = scene.camera
        self.nav = Navigator.from_camera(scene.camera)
        self.lights = [Light(tuple(l.position), tuple(l.color)) for l in scene.lights]
        self.params, self.method, self.shadows, self.look = scene.params, scene.method, scene.shadows, scene.look
        # app/model/shading.py; set by --ao, --exhausted, --refine-hits, --shadow-rays or the scene file
        self.ao, self.exhausted, self.refine_hits = scene.ao, scene.exhausted, scene.refine_hits
        self.shadow_rays = scene.shadow_rays
        self.vsync, self.auto_orbit = vsync, False
        self.deep = DeepZoomState(precision, scene)   # --precision (app/view/deep_zoom.py)
        # keys n / shift+n: the camera path file, and (Flight, start time) while it plays
        self.path_file = Path(path_file) if path_file else self.captures_dir / f"{scene.name}-path.json"
        self.playback = None
        self.held: dict[int, str] = {}        # glfw key -> motion action, while the key is down
        self.dragging, self._cursor = False, (0.0, 0.0)
        self.frames_rendered = self.presents = 0
        self.shader_errors: list[str] = []
        self.title = ""
        self._rendered_key = self._failed_key = None   # of the full-size image
        self._reduced_key = None                        # of the reduced-size image (flight)
        self._shown = "full"                            # which of the two is on screen
        self._generation = 0                  # bumped by every file change, part of the render key
        self._needs_present = False
        self._frame_ms = None
        self._timings: dict[str, float] = {}
        self._last_tick = clock()
        self._last_poll = time.monotonic()
        self._open(scene, scene_file, vsync, refine, target_ms)

    def _open(self, scene: Scene, scene_file, vsync: bool, refine: int, target_ms: float) -> None:
        """The window, its GL context, the renderers and the panel; the scene file's first reading."""
        self.window = open_window(scene.width, scene.height, f"mandelbulb {scene.name}")
        try:
            self.ctx = moderngl.create_context(require=REQUIRED_GL)
        except Exception as e:
            self._destroy_window()
            raise UserError(no_gl_sentence(str(e).strip().splitlines()[0] if str(e).strip() else "")) from None
        glfw.swap_interval(int(vsync))
        fw, fh = glfw.get_framebuffer_size(self.window)
        self.renderer = Renderer(self.ctx, max(fw, 1), max(fh, 1), shader_dir=self.shader_dir)
        self.refiner = Refiner(self.renderer, refine)   # app/view/progressive.py: samples while nothing moves
        self.flight = Flight(self.ctx, target_ms=target_ms, shader_dir=self.shader_dir)
        self.upscaler = Upscaler(self.ctx)
        self.framebuffer_size = (fw, fh)
        self.panel = self._open_panel()
        self._shipped_de = de_sources(SHADER_DIR, self.fractal)   # what the fractal's CPU DE mirrors
        self._de_cache: dict[tuple, float] = {}
        self._de_mode, self._de_program = "cpu", None   # _de_program: the GPU DE probe (status.de_at)
        self._update_de_mode()
        self.scene_file = Path(scene_file) if scene_file else None
        self._file_scene = self._read_scene_file() if self.scene_file else None
        self._mtimes = self._snapshot()
        self._install_callbacks()

    # -- window -----------------------------------------------------------------------------------
    def _open_panel(self):
        """The on-screen panel, or None with a one-line warning where ImGui cannot run here."""
        problem = PANEL_IMPORT_ERROR
        if problem is None:
            from app.view.panel import Panel, PanelError
            try:
                return Panel(self.window, grouped_bindings())
            except PanelError as e:
                problem = str(e)
        print(f"mandelbulb: warning: no on-screen panel: {problem}", file=sys.stderr, flush=True)
        return None

    def _install_callbacks(self):
        w = self.window
        # kept on self: glfw holds only a C pointer to each callback
        self._callbacks = [
            glfw.set_key_callback(w, lambda _w, key, sc, action, mods: self.on_key(key, action, mods, sc)),
            glfw.set_mouse_button_callback(w, lambda _w, b, action, mods: self.on_mouse_button(b, action, mods)),
            glfw.set_cursor_pos_callback(w, lambda _w, x, y: self.on_cursor(x, y)),
            glfw.set_scroll_callback(w, lambda _w, dx, dy: self.on_scroll(dx, dy)),
            glfw.set_framebuffer_size_callback(w, lambda _w, fw, fh: self.on_framebuffer_size(fw, fh)),
            glfw.set_window_refresh_callback(w, lambda _w: self.on_refresh()),
            glfw.set_window_focus_callback(w, lambda _w, focused: self.on_focus(focused)),
            glfw.set_char_callback(w, lambda _w, codepoint: self.on_char(codepoint)),
            glfw.set_cursor_enter_callback(w, lambda _w, entered: self.on_cursor_enter(entered)),
        ]

    def close(self):
        if self.panel:
            self.panel.close()
        self.flight.release()
        self.upscaler.release()
        self.refiner.release()
        self._release_de_program()
        self.renderer.release()
        self.ctx.release()
        self._destroy_window()

    def _destroy_window(self):
        glfw.make_context_current(None)
        glfw.destroy_window(self.window)
        glfw.terminate()

    def run(self) -> None:
        """The loop, until Esc or the window is closed."""
        self.frame()
        while not glfw.window_should_close(self.window):
            self.step()

    def step(self) -> bool:
        """One pass of the loop: wait for input (sleeping while nothing moves), poll files, draw if needed."""
        if self.held or self.auto_orbit or self.playback or self._panel_pending() or self._refining():
            glfw.poll_events()
        else:   # wake at the next file poll at the latest
            glfw.wait_events_timeout(max(1e-3, POLL_INTERVAL_S - (time.monotonic() - self._last_poll)))
        if time.monotonic() - self._last_poll >= POLL_INTERVAL_S:
            self.poll_files()
        return self.frame()


    # -- drawing ----------------------------------------------------------------------------------
    def frame(self) -> bool:
        """Advance motion to now, render if the scene changed, present. Returns whether it rendered."""
        self._advance(self.clock())
        started = time.perf_counter()
        rendered = self._render_if_needed()
        if rendered or self._needs_present or self._panel_pending():
            self._present()
        if rendered:
            ms = (time.perf_counter() - started) * 1e3
            self._frame_ms = ms if self._frame_ms is None else 0.8 * self._frame_ms + 0.2 * ms
        self._update_title()
        return rendered

    def _render_if_needed(self, full: bool = False) -> bool:
        """Render the current scene if the image on screen is not of it: at the flight's reduced
        scale while moving (unless `full`), else at full size (which also refines a reduced image)."""
        if min(self.framebuffer_size) <= 0:
            return False
        scene = self.current_scene()
        key = self._render_key(scene)
        if key == self._failed_key:
            return False
        moving = self.moving() and not full
        if moving and key == (self._reduced_key if self._shown == "reduced" else self._rendered_key):
            return False
        if not moving and key == self._rendered_key:
            if self._shown != "full":   # back to the full image of the same view (not redrawn)
                self._shown, self._needs_present = "full", True
                return False
            return self._refine(scene) if self.refiner.pending() else False
        self.renderer.precision = self.deep.precision(scene, self.camera_de())
        try:
            if moving:
                target, self._timings = self.flight.render_moving(scene, self.renderer)
            else:
                target, self._timings = self.renderer, self.renderer.render(scene)
        except ShaderError as e:   # a program this state needs was never compiled and its file is broken
            self._report_errors([str(e)])
            self._failed_key = key
            return False
        self._failed_key = None
        if target is self.renderer:
            self._rendered_key, self._shown = key, "full"
            self.refiner.reset()
        else:
            self._reduced_key, self._shown = key, "reduced"
        self.frames_rendered += 1
        return True

    def _panel_pending(self) -> bool:
        return bool(self.panel and self.panel.visible and self.panel.pending)

    def _present(self, read_back: bool = False) -> np.ndarray | None:
        """Show the last image with the panel over it; read_back: also return the window's pixels
        (RGB, row 0 at the top) as shown."""
        fw, fh = self.framebuffer_size
        image = self.flight.renderer if self._shown == "reduced" else self.renderer
        self.ctx.screen.use()
        refined = self.refiner.texture() if self._shown == "full" else None
        self.upscaler.draw(refined or image.color_texture, fw, fh)
        if self.panel and self.panel.visible:
            before = self._render_key(self.current_scene())
            self.panel.build(self)
            self.panel.render()
            if self._render_key(self.current_scene()) != before:
                self.panel.pending = max(self.panel.pending, 1)   # draw the change without waiting
        pixels = None
        if read_back:
            self.ctx.screen.viewport = (0, 0, fw, fh)
            raw = self.ctx.screen.read(viewport=(0, 0, fw, fh), components=3, alignment=1)
            pixels = np.frombuffer(raw, np.uint8).reshape(fh, fw, 3)[::-1]
        glfw.swap_buffers(self.window)
        self.presents += 1
        self._needs_present = False
        return pixels


def add_arguments(parser: argparse.ArgumentParser) -> None:
    flags.add_scene_arguments(parser)
    parser.add_argument("--vsync", action=argparse.BooleanOptionalAction, default=True,
                        help="wait for the display's refresh (toggle with v)")
    parser.add_argument("--captures", default="captures", help="folder for screenshots (key c)")
    parser.add_argument("--path", help="camera path file for keys n and shift+n (default CAPTURES/SCENE-path.json)")
    parser.add_argument("--shaders", metavar="DIR",
                        help="hot-reload the shaders from DIR (start it with `mandelbulb shaders --copy DIR`)")
    parser.add_argument("--refine", type=refine_samples, default=DEFAULT_REFINE, metavar="N",
                        help=f"while nothing moves, accumulate N jittered samples per pixel (default "
                             f"{DEFAULT_REFINE}; 1: off); the title shows how many so far")
    parser.add_argument("--target-ms", type=_target_ms, default=DEFAULT_TARGET_MS, metavar="MS",
                        help="while moving, render at a reduced resolution chosen so that a frame's GPU "
                             f"time stays under MS milliseconds (default {DEFAULT_TARGET_MS:g})")
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = "controls:\n" + "\n".join(
        f"  {', '.join(keys):16s} {text}" for keys, _, text in grouped_bindings())


def _target_ms(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (0.0 < value <= 1000.0):
        raise argparse.ArgumentTypeError(f"must be a number of milliseconds in (0, 1000], got {text!r}")
    return value


def run(args) -> int:
    scene = flags.scene_from_args(args)
    shader_dir = Path(args.shaders) if args.shaders else SHADER_DIR
    if not shader_dir.is_dir():
        raise UserError(f"--shaders {args.shaders!r} is not a folder; make one with "
                            f"`mandelbulb shaders --copy {args.shaders}`")
    viewer = Viewer(scene, scene_file=scene_file_path(args.scene), shader_dir=shader_dir,
                    captures_dir=Path(args.captures), vsync=args.vsync, target_ms=args.target_ms,
                    path_file=args.path and Path(args.path), refine=args.refine, precision=args.precision)
    try:
        print(f"mandelbulb view: {describe(viewer.ctx)}; F1 lists the keys", file=sys.stderr, flush=True)
        viewer.run()
    finally:
        viewer.close()
    return 0
