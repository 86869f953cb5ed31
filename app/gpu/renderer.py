"""The renderer: the thesis' passes on a moderngl context it is given (it owns no window).

    classic: pass 2 (one ray per pixel from the eye) -> pass 3 (normal, lights, shadow, AO)
    accel:   pass 1 (accel_pass1.comp: one primary ray per B x B block, RayAccelerationData into an
             SSBO) -> pass 2 (every pixel starts at its ring's riding distance) -> pass 3

Passes 2 and 3 exist as full-screen fragment passes (the thesis' design, `passes="fragment"`) and as
compute passes writing images (`passes="compute"`); both draw the same image. Pass 2 writes
(t, steps, hit, DE at t) into an RGBA32F texture, pass 3 the colour into another; both are full
image size. Large images are drawn in tiles (block-aligned rectangles) so that no single dispatch or
draw runs long. A PassTimer (app/gpu/timing.py) times every pass and a DECounter (app/gpu/de_counts.py)
counts DE evaluations in benchmark builds; render() only tells them where passes begin and end.

The build (fragment or compute passes, the DE's specialisation, the precision, DE counting) is one
RenderOptions (app/gpu/options.py); the DE is specialised at compile time: an integer power takes the
trig-free power map (`de="auto"`; `de="trig"` keeps Listing 2.1's trigonometry), and
`fixed_iterations` compiles the iteration count in. Programs are cached by the options, their files
and their defines, so a change of power or iterations compiles once and is then free.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from pathlib import Path

import moderngl
import numpy as np

from app.model import camera as cam
from app.model import fractals
from app.model.look import look_of
from app.gpu.de_counts import DECounter
from app.gpu.frame import Frame, accel_dtype  # noqa: F401 (Frame: importable here, as render's result)
from app.gpu.options import PASS_TYPES, RenderOptions  # noqa: F401 (PASS_TYPES: importable here, as before)
from app.gpu.pass_programs import BUNDLE_COARSE, BUNDLE_TILE, SHADOW_GROUP, SHADOW_GROUP_BYTES, PassPrograms
from app.gpu.specialisation import DE_KINDS, de_defines  # noqa: F401 (importable here, as before)
from app.model.parameters import uniform_values
from app.model.params import PIXEL_WORK_GROUP, WORK_GROUP, Scene
from app.gpu.shaders import SHADER_DIR
from app.gpu.timing import PassTimer

log = logging.getLogger(__name__)

#: Tiles are multiples of 15 pixels (3 and 5 divide it) so acceleration blocks never straddle tiles.
DEFAULT_TILE = (1920, 1080)


class Renderer(PassPrograms):
    def __init__(self, ctx: moderngl.Context, width: int, height: int, *,
                 options: RenderOptions | None = None, shader_dir: Path = SHADER_DIR,
                 tile: tuple[int, int] = DEFAULT_TILE, **option_values):
        """The build is `options`, or a RenderOptions of the keyword arguments given (its fields:
        passes, de, fixed_iterations, precision, count_de_evaluations, extra_defines), not both.
        `precision` may change between renders (an attribute). Large images are drawn in tiles of
        at most `tile` pixels."""
        if options is not None and option_values:
            raise TypeError("give either options or its fields as keyword arguments, not both")
        self.ctx = ctx
        self.options = options or RenderOptions(**option_values)
        self.shader_dir = Path(shader_dir)
        self.tile = tile
        self._bundles = None
        self._groups = None
        self._programs: dict = {}                   # PassPrograms.program: ProgramKey -> Program
        self._owns_programs = True                  # False for a sibling(): its programs are shared
        self._missing_uniforms: set[tuple[str, str]] = set()
        self.timer = PassTimer(ctx)
        self.counter: DECounter | None = None   # count_de_evaluations: sized in resize()
        self._accel = None
        self.width = self.height = 0
        self.resize(width, height)

    @property
    def precision(self) -> str:
        return self.options.precision

    @precision.setter
    def precision(self, value: str) -> None:
        self.options = dataclasses.replace(self.options, precision=value)

    # -- resources -----------------------------------------------------------------------------
    def resize(self, width: int, height: int) -> None:
        if (width, height) == (self.width, self.height):
            return
        self.release_targets()
        self.width, self.height = width, height
        self.march_texture = self.ctx.texture((width, height), 4, dtype="f4")
        self.color_texture = self.ctx.texture((width, height), 4, dtype="f4")
        for t in (self.march_texture, self.color_texture):
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.march_fbo = self.ctx.framebuffer([self.march_texture])
        self.color_fbo = self.ctx.framebuffer([self.color_texture])
        if self.options.count_de_evaluations:
            self.counter = DECounter(self.ctx, width, height)

    def release_targets(self):
        for name in ("march_fbo", "color_fbo", "march_texture", "color_texture"):
            obj = getattr(self, name, None)
            if obj is not None:
                obj.release()
        for name in ("_accel", "_bundles", "_groups"):
            buf = getattr(self, name, None)
            if buf is not None:
                buf.release()
                setattr(self, name, None)
        if self.counter is not None:
            self.counter.release()
            self.counter = None

    def sibling(self, width: int, height: int) -> "Renderer":
        """A renderer of another size with this one's build, sharing its compiled programs (a
        program's key holds no size), so that neither compiles what the other has; it leaves them
        to this renderer to release."""
        twin = Renderer(self.ctx, width, height, options=self.options, shader_dir=self.shader_dir, tile=self.tile)
        twin._programs, twin._owns_programs = self._programs, False
        return twin

    def release(self):
        """Free every GL object this renderer made (the context stays the caller's)."""
        self.release_targets()
        if self._owns_programs:          # emptied in place: a sibling compiles anew, never uses a freed one
            for p in self._programs.values():
                p.release()
            self._programs.clear()
        self._programs = {}
        self.timer.release()

    def _accel_buffer(self, block: int) -> moderngl.Buffer:
        blocks = math.ceil(self.width / block) * math.ceil(self.height / block)
        return self._buffer("_accel", blocks * accel_dtype(block).itemsize)

    # -- uniforms ------------------------------------------------------------------------------
    def _set(self, prog, name: str, value) -> None:
        if name not in prog:
            key = (id(prog), name)
            if key not in self._missing_uniforms:
                self._missing_uniforms.add(key)
                log.debug("uniform %s is not used by this program (optimised away)", name)
            return
        u = prog[name]
        if isinstance(value, np.ndarray):   # an array uniform may be cut short where its tail is unused
            u.write(value[:u.array_length].astype("f4" if value.dtype.kind == "f" else "i4").tobytes())
        else:
            u.value = value

    def _set_scene_uniforms(self, prog, scene: Scene, origin=None, jitter=(0.0, 0.0)) -> None:
        glo = prog.glo
        c, p = scene.camera, scene.params
        f, r, u = cam.basis(c.eye, c.target, c.up)
        tan_half = math.tan(math.radians(c.fov) / 2.0)
        whole = (self.width, self.height) if origin is None else (scene.width, scene.height)
        values = {
            "uEye": tuple(c.eye), "uForward": tuple(f), "uRight": tuple(r), "uUp": tuple(u),
            "uTanHalfFov": tan_half, "uImageSize": (self.width, self.height),
            "uPixelOrigin": tuple(origin or (0, 0)), "uWholeImageSize": whole,
            "uPixelAngle": float(cam.pixel_angle(c.fov, whole[1])),
            **fractals.radii(scene.fractal, p),
            "uLightPosition": np.array([l.position for l in scene.lights], dtype="f4"),
            "uLightColor": np.array([l.color for l in scene.lights], dtype="f4"),
            "uJitter": (float(jitter[0]), float(jitter[1])), "uPenumbra": look_of(scene).penumbra,
        }
        values.update(uniform_values(p))
        for name, value in values.items():
            self._set(glo, name, value)

    # -- rendering -----------------------------------------------------------------------------
    def tiles(self, block: int):
        """Block-aligned rectangles (x0, y0, x1, y1) in image pixels (y from the top)."""
        tw = max(block, self.tile[0] // block * block)
        th = max(block, self.tile[1] // block * block)
        for y0 in range(0, self.height, th):
            for x0 in range(0, self.width, tw):
                yield x0, y0, min(x0 + tw, self.width), min(y0 + th, self.height)

    def _default_framebuffer(self) -> moderngl.Framebuffer:
        if not hasattr(self, "_framebuffer0"):
            self._framebuffer0 = self.ctx.detect_framebuffer(0)
        return self._framebuffer0

    def render(self, scene: Scene, progress=None, origin: tuple[int, int] | None = None,
               jitter: tuple[float, float] = (0.0, 0.0)) -> dict[str, float]:
        """Run the scene's passes into march_texture and color_texture.

        With `origin` (x0, y0) the targets hold the part of the scene's whole scene.width x
        scene.height image whose top-left pixel is (x0, y0), a multiple of the block size (a poster
        tile, app/output/poster.py); without it the targets are the whole image. `jitter` moves every ray
        by the same subpixel offset (pixels; app/gpu/antialias.py draws the samples of a still with it).

        Returns the GPU ms per pass of the newest frame whose timer queries have finished, without
        waiting for them (usually an earlier frame; `self.timer.wait()` gives this frame's).
        progress, if given, is called with the fraction done after each tile of each pass (it
        waits for the GPU, so pass it only for long renders).
        """
        progs = self.programs_for(scene)
        block = scene.params.block
        if origin is not None and (origin[0] % block or origin[1] % block):
            raise ValueError(f"a tile's origin must be a multiple of the block size {block}, got {origin}")
        previous_fbo = self.ctx.fbo or self._default_framebuffer()
        for name, prog in progs.items():
            self._set_scene_uniforms(prog, scene, origin, jitter)
            if not prog.is_compute:
                prog.vertex_array()   # created outside the timer queries
        self._bind_buffers(progs, block)

        tiles = list(self.tiles(block))
        work, done = len(tiles) * len(progs), 0
        self.timer.begin_frame()
        if self.counter:
            self.counter.begin_frame()
        for name, prog in progs.items():
            if self.counter:
                self.counter.begin(name)
            self.timer.begin(name)
            self._begin_pass(name, prog)
            for x0, y0, x1, y1 in tiles:
                self._run_tile(name, prog, block, x0, y0, x1, y1)
                done += 1
                if progress is not None:
                    self.ctx.finish()
                    progress(done / work)
            self.timer.end()
            if self.counter:
                self.counter.end(name)
        self.timer.end_frame()
        self.ctx.memory_barrier()
        previous_fbo.use()     # leave the caller's framebuffer bound (and ours free to release)
        self.last_timings_ms = self.timer.poll()
        return self.last_timings_ms

    def _buffer(self, name: str, size: int) -> moderngl.Buffer:
        """The SSBO kept in attribute `name`, (re)made at `size` bytes."""
        buf = getattr(self, name)
        if buf is None or buf.size != size:
            if buf is not None:
                buf.release()
            buf = self.ctx.buffer(reserve=size)
            setattr(self, name, buf)
        return buf

    def _bind_buffers(self, progs: dict, block: int) -> None:
        """Pass 1's SSBO and the shadow bundles' or groups' buffer bound, with the uniforms that index them."""
        blocks_per_row = math.ceil(self.width / block)
        if "pass1" in progs:
            self._accel_buffer(block).bind_to_storage_buffer(0)
            for name in ("pass1", "pass2"):
                self._set(progs[name].glo, "uBlocksPerRow", blocks_per_row)
        self._set(progs["pass3"].glo, "uMarch", 0)
        if "bundle" in progs:   # 8 floats per fine tile, then per coarse tile (shaders/shadow_bundle_data.glsl)
            side = BUNDLE_TILE * BUNDLE_COARSE
            fine_row, coarse_row = math.ceil(self.width / BUNDLE_TILE), math.ceil(self.width / side)
            fine = fine_row * math.ceil(self.height / BUNDLE_TILE)
            self._buffer("_bundles", 32 * (fine + coarse_row * math.ceil(self.height / side))).bind_to_storage_buffer(3)
            for name in ("bundle", "pass3"):
                self._set(progs[name].glo, "uBundleTiles", (fine_row, fine))
                self._set(progs[name].glo, "uCoarseBundlesPerRow", coarse_row)
            self._set(progs["bundle"].glo, "uMarch", 0)
        if "groups" in progs:   # shaders/shadow_group_data.glsl
            per_row = math.ceil(self.width / SHADOW_GROUP)
            size = SHADOW_GROUP_BYTES * per_row * math.ceil(self.height / SHADOW_GROUP)
            self._buffer("_groups", size).bind_to_storage_buffer(2)
            for name in ("groups", "pass3"):
                self._set(progs[name].glo, "uGroupsPerRow", per_row)
            self._set(progs["groups"].glo, "uMarch", 0)

    def _begin_pass(self, name, prog) -> None:
        """What a pass needs before its first tile: the barrier that makes the earlier passes' writes
        visible to it, and its targets bound. Its tiles write disjoint pixels and read only earlier
        passes, so they need no barrier between them and may overlap on the GPU (a barrier per tile
        would make each tile wait for the last warp of the one before)."""
        if name == "pass1":
            return
        if name == "pass2":
            self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
        else:
            self.ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT | moderngl.FRAMEBUFFER_BARRIER_BIT
                                    | moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT | moderngl.SHADER_STORAGE_BARRIER_BIT)
            self.march_texture.use(0)
        if prog.is_compute and name not in ("bundle", "groups"):
            if name == "pass2":
                self.march_texture.bind_to_image(0, read=False, write=True)
            else:
                self.color_texture.bind_to_image(1, read=False, write=True)

    def _run_tile(self, name, prog, block, x0, y0, x1, y1):
        """One tile of a pass (after _begin_pass)."""
        if name == "pass1":
            bx0, by0 = x0 // block, y0 // block
            bx1, by1 = math.ceil(x1 / block), math.ceil(y1 / block)
            self._set(prog.glo, "uBlockOrigin", (bx0, by0))
            self._set(prog.glo, "uBlockEnd", (bx1, by1))
            prog.glo.run(math.ceil((bx1 - bx0) / WORK_GROUP[0]), math.ceil((by1 - by0) / WORK_GROUP[1]))
            return
        if name == "bundle":   # in coarse bundle tiles; a coarse tile that straddles two tiles is
            # computed by both, with the same result (pass 2 has finished for every tile)
            side = BUNDLE_TILE * BUNDLE_COARSE
            b0 = (x0 // side, y0 // side)
            b1 = (math.ceil(x1 / side), math.ceil(y1 / side))
            self._set(prog.glo, "uTileOrigin", b0)
            self._set(prog.glo, "uTileEnd", b1)
            prog.glo.run(b1[0] - b0[0], b1[1] - b0[1])   # a work group per coarse tile
            return
        if name == "groups":   # in shadow groups; one that straddles two tiles is computed by both, alike
            q0 = (x0 // SHADOW_GROUP, y0 // SHADOW_GROUP)
            q1 = (math.ceil(x1 / SHADOW_GROUP), math.ceil(y1 / SHADOW_GROUP))
            self._set(prog.glo, "uTileOrigin", q0)
            self._set(prog.glo, "uTileEnd", q1)
            prog.glo.run(math.ceil((q1[0] - q0[0]) / PIXEL_WORK_GROUP[0]), math.ceil((q1[1] - q0[1]) / PIXEL_WORK_GROUP[1]))
            return
        if prog.is_compute:
            self._set(prog.glo, "uTileOrigin", (x0, y0))
            self._set(prog.glo, "uTileEnd", (x1, y1))
            prog.glo.run(math.ceil((x1 - x0) / PIXEL_WORK_GROUP[0]), math.ceil((y1 - y0) / PIXEL_WORK_GROUP[1]))
            return
        fbo = self.march_fbo if name == "pass2" else self.color_fbo
        fbo.use()
        # image rows run top-down, framebuffer rows bottom-up
        fbo.viewport = (x0, self.height - y1, x1 - x0, y1 - y0)
        prog.vertex_array().render(moderngl.TRIANGLES, vertices=3)

    def read(self) -> Frame:
        """The last render as numpy arrays, row 0 = top of the image."""
        def grab(fbo):
            fbo.viewport = (0, 0, self.width, self.height)
            a = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype="f4")
            return a.reshape(self.height, self.width, 4)[::-1]
        march = grab(self.march_fbo)
        color = np.ascontiguousarray(grab(self.color_fbo))
        hit = march[..., 2] > 0.5
        depth = np.where(hit, march[..., 0], np.inf).astype("f4")
        return Frame(color=color, depth=np.ascontiguousarray(depth),
                     steps=np.ascontiguousarray(march[..., 1]),
                     timings_ms=dict(getattr(self, "last_timings_ms", {})),
                     de_evaluations=dict(self.counter.counts) if self.counter else {},
                     de_iterations=dict(self.counter.iterations) if self.counter else {})
