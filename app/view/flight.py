"""Smooth flight at any window size: while the view moves, render at a reduced resolution whose GPU
time holds a target, and upscale it to the window; once it stops, the caller renders at full size.

The GPU time of the passes grows with the pixel count, the square of the linear scale s (plus a
part that does not depend on the size). A frame of m ms at scale s therefore asks for the scale
s sqrt(target / m) to take `target` ms. `ScaleController` moves s on a geometric ladder (steps of
2^(1/8), about 9 % in width, 16 % in time) with hysteresis:

    m > target                  too slow: down to the ladder step at or below s sqrt(HEADROOM target / m)
    m < RAISE_BELOW x target    clearly fast: up to the step at or below that, at most RAISE_STEPS steps
    otherwise                   keep s

A step on the ladder lands at HEADROOM x target or up to one step (16 %) below it, 0.71 .. 0.85 of
the target, inside the band where s is kept, so s does not flip between two sizes while the view's
cost stays the same. The frame's time is the sum of the passes' GPU timer queries, or its wall time
where a driver's timer reads garbage (app/gpu/frame_timing.py: GARBAGE_TIMER_MS). A renderer may report the
timings of an earlier frame (timer queries read from a ring without waiting), so after a change of
scale the next SETTLE_FRAMES measurements, which may still be of the old size, are not acted on.

`Flight` holds the controller and a second `Renderer` for the reduced size (the first renderer,
the caller's, stays at full size: its image is the one that captures read and that the view
refines to), and `Upscaler` draws either image over a framebuffer of any size. The viewer and the
headless flight benchmark (app/measure/bench/flight.py, the `flight` suite) both fly through `Flight.render_moving`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import moderngl

from app.gpu.frame_timing import GARBAGE_TIMER_MS
from app.model.params import Scene
from app.gpu.renderer import Renderer
from app.gpu.shaders import SHADER_DIR

DEFAULT_TARGET_MS = 16.0
#: scales are 2^(-k / LADDER_STEPS_PER_OCTAVE), k = 0 .. LADDER_STEPS_PER_OCTAVE * LADDER_OCTAVES
LADDER_STEPS_PER_OCTAVE = 8
LADDER_OCTAVES = 4              # down to 1/16 of the width: 240 x 135 of a 3840 x 2160 window
HEADROOM = 0.85                 # aim below the target: frames vary as the view moves
RAISE_BELOW = 0.6               # raise the scale only for frames under this fraction of the target
RAISE_STEPS = 3                 # at most this many ladder steps up per frame (a cheap frame may be luck)
SETTLE_FRAMES = 4               # measurements ignored after a change: a timer ring's depth of lag


def ladder_scale(k: int) -> float:
    return 2.0 ** (-k / LADDER_STEPS_PER_OCTAVE)


LADDER_MAX_K = LADDER_STEPS_PER_OCTAVE * LADDER_OCTAVES
MIN_SCALE = ladder_scale(LADDER_MAX_K)


def frame_time_ms(timings_ms: dict[str, float], wall_ms: float) -> float | None:
    """A frame's time for the controller: the passes' GPU ms, or the wall ms where a timer is garbage;
    None where there are no timings yet (a timer ring's first frames: the wall time of a render that
    does not wait for the GPU says nothing)."""
    if not timings_ms:
        return None
    if any(not math.isfinite(v) or v >= GARBAGE_TIMER_MS for v in timings_ms.values()):
        return wall_ms
    return float(sum(timings_ms.values()))


class ScaleController:
    """The render scale from measured frame times (module docstring). No GL: unit-testable."""

    def __init__(self, target_ms: float = DEFAULT_TARGET_MS):
        self.target_ms = float(target_ms)
        self.k = 0                 # ladder index: scale = 2^(-k / 8)
        self._settling = 0         # measurements still to ignore after a change

    @property
    def scale(self) -> float:
        return ladder_scale(self.k)

    def update(self, frame_ms: float | None) -> float:
        """Feed the time of a frame drawn at the current scale; returns the scale for the next one."""
        if frame_ms is None or not (frame_ms > 0.0 and math.isfinite(frame_ms)):
            return self.scale
        if self._settling:
            self._settling -= 1
            return self.scale
        if frame_ms > self.target_ms or frame_ms < RAISE_BELOW * self.target_ms:
            wanted = self.scale * math.sqrt(HEADROOM * self.target_ms / frame_ms)
            # the ladder step at or below `wanted` (1e-9: a float exactly on a step stays on it)
            k = math.ceil(-LADDER_STEPS_PER_OCTAVE * math.log2(wanted) - 1e-9)
            if frame_ms > self.target_ms:
                k = max(k, self.k + 1)           # too slow: at least one step down
            else:
                k = max(min(k, self.k - 1), self.k - RAISE_STEPS)   # fast: up, a few steps at most
            k = min(max(k, 0), LADDER_MAX_K)
            if k != self.k:
                self.k, self._settling = k, SETTLE_FRAMES
        return self.scale


def reduced_size(width: int, height: int, scale: float) -> tuple[int, int]:
    return max(1, round(width * scale)), max(1, round(height * scale))


class Flight:
    """The reduced-resolution renderer and its controller."""

    def __init__(self, ctx: moderngl.Context, *, target_ms: float = DEFAULT_TARGET_MS,
                 shader_dir: Path = SHADER_DIR, enabled: bool = True):
        self.ctx, self.shader_dir = ctx, Path(shader_dir)
        self.controller = ScaleController(target_ms)
        self.enabled = enabled
        self.renderer: Renderer | None = None   # made at the first reduced frame
        self.last_frame_ms: float | None = None   # the controller's last input
        #: the controller's input; tests put in a fake frame time here
        self.measure = frame_time_ms

    @property
    def target_ms(self) -> float:
        return self.controller.target_ms

    @target_ms.setter
    def target_ms(self, value: float) -> None:
        self.controller.target_ms = float(value)

    @property
    def scale(self) -> float:
        return self.controller.scale if self.enabled else 1.0

    def render_moving(self, scene: Scene, full: Renderer) -> tuple[Renderer, dict[str, float]]:
        """Draw one frame of motion of `scene` (at `full`'s size) at the current scale: with the
        reduced renderer, or with `full` where the scale is 1. Feeds the controller with its time.
        Returns the renderer that holds the image and the GPU ms per pass. Raises ShaderError as
        Renderer.render does."""
        scale = self.scale
        target = full
        if scale < 1.0:
            width, height = reduced_size(full.width, full.height, scale)
            if self.renderer is None:
                self.renderer = full.sibling(width, height)   # full's build and compiled programs
            self.renderer.resize(width, height)
            self.renderer.precision = full.precision   # the full-size view's (app/view/deep_zoom.py)
            target = self.renderer
            scene = dataclasses.replace(scene, width=width, height=height)
        started = time.perf_counter()
        timings = target.render(scene)
        wall_ms = (time.perf_counter() - started) * 1e3
        self.last_frame_ms = self.measure(timings, wall_ms)
        if self.enabled:
            self.controller.update(self.last_frame_ms)
        return target, timings

    def reload_changed(self) -> list[str]:
        return self.renderer.reload_changed() if self.renderer else []

    def release(self) -> None:
        if self.renderer is not None:
            self.renderer.release()
            self.renderer = None


# A full-screen triangle (positions from gl_VertexID, no vertex buffer) that samples an image: the
# presentation step, not part of the thesis' passes, so it lives here and not in shaders/.
_UPSCALE_VERTEX = """#version 430
out vec2 vUv;
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    vUv = p;
    gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0);
}
"""
_UPSCALE_FRAGMENT = """#version 430
uniform sampler2D uImage;
in vec2 vUv;
out vec4 fragColor;
void main() { fragColor = vec4(texture(uImage, vUv).rgb, 1.0); }
"""


class Upscaler:
    """Draws a renderer's colour image over the whole of the bound framebuffer: bilinear where the
    sizes differ, texel for pixel where they match (the image exactly as rendered)."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.program = ctx.program(vertex_shader=_UPSCALE_VERTEX, fragment_shader=_UPSCALE_FRAGMENT)
        self.vao = ctx.vertex_array(self.program, [])
        # samplers, so the renderer's own textures keep their NEAREST filter
        self.linear = ctx.sampler(filter=(moderngl.LINEAR, moderngl.LINEAR), repeat_x=False, repeat_y=False)
        self.nearest = ctx.sampler(filter=(moderngl.NEAREST, moderngl.NEAREST), repeat_x=False, repeat_y=False)

    def draw(self, texture: moderngl.Texture, width: int, height: int) -> None:
        """Fill a width x height viewport of the bound framebuffer with `texture`."""
        sampler = self.nearest if texture.size == (width, height) else self.linear
        self.ctx.viewport = (0, 0, width, height)
        texture.use(0)
        sampler.use(0)
        self.program["uImage"].value = 0
        self.vao.render(moderngl.TRIANGLES, vertices=3)
        sampler.clear(0)   # unit 0 back to the textures' own filters (the renderer's pass 3 uses it)

    def release(self) -> None:
        for obj in (self.vao, self.program, self.linear, self.nearest):
            obj.release()
