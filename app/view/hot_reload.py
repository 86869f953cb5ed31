"""The viewer's hot reload: every POLL_INTERVAL_S the stamps of all files under the shader folder
and of the scene file (app/watch.py); a changed shader recompiles the programs that include it,
a changed scene file is merged into the view."""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

from app import watch
from app.model.look import DEFAULT_LOOK, LOOKS
from app.model.params import PARAMETERS, Light, ParameterError, Scene, load_scene
from app.gpu.shaders import SHADER_DIR
from app.view.navigation import Navigator
from app.view.status import de_sources


class HotReload:
    """Viewer's part: shader and scene files polled and reloaded."""

    def _snapshot(self) -> dict[Path, tuple[int, int]]:
        files = [p for p in self.shader_dir.rglob("*") if p.is_file()]
        if self.scene_file:
            files.append(self.scene_file)
        return watch.stamps(files)

    def poll_files(self) -> list[Path]:
        """Reload what changed on disk since the last poll; returns the changed files."""
        self._last_poll = time.monotonic()
        now = self._snapshot()
        changed = watch.changed(self._mtimes, now)
        self._mtimes = now
        if not changed:
            return []
        if self.scene_file in changed:
            self._reload_scene_file()
        if any(p != self.scene_file for p in changed):
            errors = self.renderer.reload_changed() + self.flight.reload_changed()
            if errors:
                self._report_errors(errors)
            elif self.shader_errors:
                print("mandelbulb: shaders compile again", file=sys.stderr, flush=True)
                self.shader_errors = []
            self._generation += 1   # draw again: with the new programs, or retry a state that failed
            self._update_de_mode()
        self._update_title()
        return changed

    def _report_errors(self, errors: list[str]):
        lines = list(dict.fromkeys(line for e in errors for line in e.splitlines() if line.strip()))
        self.shader_errors = lines
        for line in lines:
            print(line, file=sys.stderr, flush=True)

    def _read_scene_file(self) -> Scene | None:
        try:
            return load_scene(str(self.scene_file))
        except ParameterError as e:
            print(f"mandelbulb: error: {e}", file=sys.stderr, flush=True)
            return None

    def _reload_scene_file(self):
        """Apply what changed in the file since it was last read (flags given at start stay in force
        for everything else; the window keeps its size)."""
        new, old = self._read_scene_file(), self._file_scene
        if new is None:
            return
        default = Scene()
        old = old or default
        values = {f: getattr(self.params, f) for f in PARAMETERS}
        for f in PARAMETERS:
            if getattr(new.params, f) != getattr(old.params, f):
                values[f] = getattr(new.params, f)
        self.params = dataclasses.replace(self.params, **values)
        if new.method != old.method:
            self.method = new.method
        if new.shadows != old.shadows:
            self.shadows = new.shadows
        for key in ("ao", "exhausted", "refine_hits", "shadow_rays"):   # app/model/shading.py
            if getattr(new, key) != getattr(old, key):
                setattr(self, key, getattr(new, key))
        if new.look != old.look:
            self.look = new.look or LOOKS[DEFAULT_LOOK]
        if new.lights != old.lights:
            self.lights = [Light(tuple(l.position), tuple(l.color)) for l in new.lights]
        if new.camera != old.camera:
            self.home = new.camera
            self.nav = Navigator.from_camera(new.camera, speed=self.nav.speed)
        if new.fractal != old.fractal:     # another shader file, and another CPU mirror of it
            self.fractal = new.fractal
            self._shipped_de = de_sources(SHADER_DIR, self.fractal)
            self._update_de_mode()
        self._file_scene = new
        print(f"mandelbulb: reloaded {self.scene_file}", file=sys.stderr, flush=True)
