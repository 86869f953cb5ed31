"""What the viewer shows about itself: the scene it would draw now, its render key, frame rate and
pass timings, the DE at the camera and where it comes from, the zoom depth against float32's
limit, the resolution while flying, and the window title."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import moderngl
import numpy as np

from app.reference.precision import resolution_limit
from app.gpu.de_probe import gpu_de, probe_program
from app.gpu.pass_programs import marches_bundles
from app.model import fractals
from app.gpu.shaders import ShaderError, load
from app.model.look import look_name
from app.model.params import Light, Scene
from app.view.window import glfw


def de_sources(shader_dir: Path, fractal: str = fractals.DEFAULT) -> str | None:
    """The DE program's text with its includes (de_probe.comp: the fractal's file at a point), None
    if unreadable."""
    try:
        return load("de_probe.comp", {"FRACTAL": fractal}, shader_dir=shader_dir).text
    except ShaderError:
        return None


class Status:
    """Viewer's part: its state as a scene, and the numbers the panel and the title show."""

    def current_scene(self) -> Scene:
        fw, fh = self.framebuffer_size
        return Scene(name=self.name, description=self.description, camera=self.nav.camera(),
                     lights=[Light(tuple(l.position), tuple(l.color)) for l in self.lights],
                     params=self.params, method=self.method, shadows=self.shadows,
                     width=max(fw, 1), height=max(fh, 1), fractal=self.fractal, look=self.look,
                     ao=self.ao, exhausted=self.exhausted, refine_hits=self.refine_hits,
                     shadow_rays=self.shadow_rays)

    def _render_key(self, scene: Scene) -> str:
        d = scene.to_dict()
        if scene.method == "classic":
            d["params"]["block"] = None   # classic draws the same image for either block size
        d.pop("name"), d.pop("description")
        return json.dumps([d, self._generation], sort_keys=True)

    def camera_de(self) -> float:
        return self.de_at(self.nav.eye)

    @property
    def fps(self) -> float | None:
        return 1000.0 / self._frame_ms if self._frame_ms else None

    @property
    def timings_ms(self) -> dict[str, float]:
        """GPU ms per pass of the last render."""
        return self._timings

    @property
    def de_source(self) -> str:
        """Where the navigation's DE comes from: "CPU mirror" (app/reference/de.py; fractals/mandelbulb.glsl is the shipped one),
        "GPU" (fractals/mandelbulb.glsl or its DE was edited: the shader's own DE at the point, app/gpu/de_probe.py) or "stale" (it
        was edited and its DE does not run on the GPU, so the mirror of the shipped one stands in)."""
        return {"cpu": "CPU mirror", "gpu": "GPU", "stale": "stale"}[self._de_mode]

    def _update_de_mode(self) -> None:
        """After a shader change: the CPU mirror while the DE's sources are the shipped ones, else the
        GPU's DE if it compiles and runs, else stale."""
        self._de_cache.clear()
        self._release_de_program()     # the shaders changed: the next GPU probe compiles them anew
        self._de_mode = "cpu" if de_sources(self.shader_dir, self.fractal) == self._shipped_de else "gpu"
        if self._de_mode == "gpu":
            self.de_at(self.nav.eye)   # a first probe: compiles, or turns the mode to stale

    def zoom_depth(self) -> float:
        """How much larger the nearby surface appears than from the scene's camera: the ratio of the
        DEs at the two eyes (the distance to the surface, up to the DE's bound) times the ratio of
        tan(fov / 2) (the zoom of the lens). inf where the camera is inside the set."""
        here = self.camera_de()
        if here <= 0:
            return math.inf
        lens = math.tan(math.radians(self.home.fov) / 2) / math.tan(math.radians(self.nav.fov) / 2)
        return self.de_at(np.asarray(self.home.eye)) / here * lens

    def float32_limit(self) -> float:
        """The surface distance below which this view cannot be resolved in float32 (app/reference/precision.py,
        exact float32 arithmetic; a GPU's built-ins only make it larger)."""
        return resolution_limit(self.current_scene())

    def moving(self) -> bool:
        """An animation is under way (keys held, a drag, the light orbiting, a panel widget held):
        frames are drawn at the flight's reduced scale."""
        return bool(self.held or self.dragging or self.auto_orbit or (self.panel and self.panel.active))

    @property
    def shown_size(self) -> tuple[int, int]:
        """Size of the image on screen (reduced while flying)."""
        r = self.flight.renderer if self._shown == "reduced" else self.renderer
        return r.width, r.height

    def resolution_text(self) -> str:
        fw, fh = self.framebuffer_size
        w, h = self.shown_size
        if self._shown == "reduced":
            return f"flying at {w}x{h} of {fw}x{fh} (scale {w / max(fw, 1):.2f})"
        return f"resolution {fw}x{fh} (scale 1)"

    def _release_de_program(self) -> None:
        if self._de_program is not None:
            self._de_program.release()
            self._de_program = None

    def de_at(self, point) -> float:
        """DE at a point by the fractal's float64 mirror (app/reference/de.py of shaders/fractals/mandelbulb.glsl;
        tests/view/test_viewer.py checks it against the shader's own value at the camera). Not the GPU's
        float32 value: within 1e-3 of the surface the iteration is chaotic and float32 orbits drift
        (measured on llvmpipe: typically 1e-5, at worst 1e-3 off, sometimes positive inside the set),
        enough to let the camera slip in. Once the fractal's file differs from the shipped one, the
        mirror no longer describes it:
        then the shader's own DE is evaluated on the GPU (float32, the risk above accepted), and where
        that fails the mode is "stale" (see de_source) and the mirror stands in."""
        p = self.params
        if self._de_mode == "gpu":
            key = (tuple(float(x) for x in point), p.power, p.iterations, p.bailout)
            if key not in self._de_cache:
                try:
                    if self._de_program is None:     # compiled once per shader change, not per frame
                        self._de_program = probe_program(self.ctx, self.shader_dir, fractal=self.fractal)
                    value = float(gpu_de(self.ctx, [point], p, fractal=self.fractal, program=self._de_program)[0])
                except (ShaderError, moderngl.Error) as e:
                    first = str(e).strip().splitlines()
                    print(f"mandelbulb: the DE of the edited fractals/{self.fractal}.glsl does not run on the GPU, navigation "
                          f"uses the CPU mirror of the shipped one (stale): {first[0] if first else e}",
                          file=sys.stderr, flush=True)
                    self._de_mode = "stale"
                    return self.de_at(point)
                if len(self._de_cache) > 64:
                    self._de_cache.clear()
                self._de_cache[key] = value
            return self._de_cache[key]
        return float(fractals.cpu_de(self.fractal, point, p))

    def _update_title(self):
        parts = [f"mandelbulb {self.name}"]
        if self._frame_ms:
            parts.append(f"{1000.0 / self._frame_ms:.1f} fps")
        if self._timings:
            parts.append(" ".join(f"{k} {v:.2f}" for k, v in self._timings.items()) + " ms")
        parts.append(f"{self.method} {self.params.block}x{self.params.block}" if self.method == "accel"
                     else "classic")
        parts.append(f"shadows {'on' if self.shadows else 'off'}"
                     + (" (bundles)" if self.shadows and marches_bundles(self.renderer.precision) else ""))
        parts.append(f"look {look_name(self.look)}")
        if self.refiner.target > 1:
            parts.append(f"samples {max(self.refiner.count, 1)}/{self.refiner.target}")
        parts.append(f"scale {self.shown_size[0] / max(self.framebuffer_size[0], 1):.2f}"
                     if self._shown == "reduced" else "scale 1")
        d = self.camera_de()
        parts.append(f"DE {d:.4g}" + {"cpu": "", "gpu": " (GPU)",
                                      "stale": " (stale: CPU mirror of the shipped fractals/mandelbulb.glsl)"}[self._de_mode]
                     + ("" if d > 0 else " (inside the set: press r)"))
        parts.append(self.deep.title(self.zoom_depth(), self.renderer.precision))
        p = self.params
        roll = math.degrees(self.nav.roll)
        roll = f" roll {roll:.0f}" if abs(roll) >= 0.5 else ""
        parts.append(f"speed {self.nav.speed:.3g} fov {self.nav.fov:.3g}{roll} | iter {p.iterations} steps {p.steps} alpha {p.alpha:g} "
                     f"power {p.power:g}")
        if self.shader_errors:
            parts.append("SHADER ERROR (see terminal)")
        title = " | ".join(parts)
        if title != self.title:
            self.title = title
            glfw.set_window_title(self.window, title)
