"""Frames read back from the GPU without stalling it: a ring of buffers, each filled by the GPU in its
command stream and read by the CPU a few frames later.

    render(scene, tag)   draw the scene (its look's samples, app/gpu/antialias.py), queue its read-back
                         into the next slot, fence it; returns the frames that had to be taken to free
                         that slot (the oldest), as (tag, pixels), in submission order
    drain()              the frames still in the ring, oldest first

A slot is taken only when the ring comes round to it again, `depth` frames later, and its fence is
waited on outside the GIL (glClientWaitSync through ctypes): while the CPU copies frame N out, the GPU
draws frames N + 1 .. N + depth - 1, and the threads that write or encode earlier frames keep running.

What is read is what the output needs:
    rgb8   the colour as PNG and video frames store it, (H, W, 3) uint8, rows from the top: packed on
           the GPU (shaders/pack_rgb8.comp, the very conversion of app/output/images.py) into the
           slot's buffer, 3 bytes a pixel instead of Renderer.read()'s 32
    float  a Frame as Renderer.read() gives it (colour RGBA, depth, steps: what an EXR holds), the
           colour and the march textures copied into the slot's pixel buffers (texture.read_into)
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math

import moderngl
import numpy as np

from app.gpu.antialias import drawn
from app.gpu.frame import Frame

KINDS = ("rgb8", "float")
#: slots in the ring: frame N is copied out while N + 1 and N + 2 are drawn
RING_DEPTH = 3
_LOCAL_SIZE = 64          # shaders/pack_rgb8.comp
_ROW_GROUPS = 1024        # work groups per row of its dispatch grid (GL guarantees 65535)
_PACKED_BINDING = 4

GL_SYNC_GPU_COMMANDS_COMPLETE = 0x9117
GL_SYNC_FLUSH_COMMANDS_BIT = 0x1
GL_TIMEOUT_EXPIRED = 0x911B
GL_WAIT_FAILED = 0x911D
_WAIT_NS = 1_000_000_000   # one wait; repeated until the fence is reached


def _load_sync():
    """glFenceSync, glClientWaitSync and glDeleteSync of the current context (glvnd's libOpenGL,
    as app/gpu/timing.py loads its queries). ctypes releases the GIL for the call."""
    for name in ("libOpenGL.so.0", ctypes.util.find_library("OpenGL"), "libGL.so.1"):
        if not name:
            continue
        try:
            lib = ctypes.CDLL(name)
            fns = {n: getattr(lib, n) for n in ("glFenceSync", "glClientWaitSync", "glDeleteSync")}
        except (OSError, AttributeError):
            continue
        fns["glFenceSync"].restype = ctypes.c_void_p
        fns["glFenceSync"].argtypes = [ctypes.c_uint, ctypes.c_uint]
        fns["glClientWaitSync"].restype = ctypes.c_uint
        fns["glClientWaitSync"].argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_uint64]
        fns["glDeleteSync"].argtypes = [ctypes.c_void_p]
        return fns
    raise RuntimeError("no GL library with fence syncs (libOpenGL.so.0) could be loaded")


class _Slot:
    def __init__(self, ctx, kind: str, width: int, height: int):
        pixels = width * height
        if kind == "rgb8":   # whole words: 4 pixels in 3 (shaders/pack_rgb8.comp)
            self.buffers = {"rgb": ctx.buffer(reserve=12 * math.ceil(pixels / 4))}
        else:
            self.buffers = {"colour": ctx.buffer(reserve=16 * pixels), "march": ctx.buffer(reserve=16 * pixels)}
        self.fence = None
        self.tag = None
        self.meta: dict = {}

    def release(self):
        for b in self.buffers.values():
            b.release()


class Readback:
    """A ring of `depth` read-back slots for frames of the renderer's size, of one kind (KINDS)."""

    def __init__(self, renderer, kind: str = "rgb8", depth: int = RING_DEPTH, allocate=None):
        """`allocate(shape)`: where an rgb8 frame is read into, an (H, W, 3) uint8 array (default: a new
        one), e.g. a frame writer's shared memory (app/output/frame_writer.py)."""
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        if depth < 1:
            raise ValueError(f"depth must be at least 1, got {depth}")
        self.renderer, self.ctx, self.kind = renderer, renderer.ctx, kind
        self.width, self.height = renderer.width, renderer.height
        self._gl = _load_sync()
        self._slots = [_Slot(self.ctx, kind, self.width, self.height) for _ in range(depth)]
        self._next = 0
        self._allocate = allocate or (lambda shape: np.empty(shape, np.uint8))
        self._pack = renderer.program({"compute_shader": "pack_rgb8.comp"}, {}) if kind == "rgb8" else None

    # -- the GPU's side -----------------------------------------------------------------------------
    def render(self, scene, tag) -> list[tuple[object, object]]:
        """Draw `scene` and queue its read-back under `tag`; returns the (tag, pixels) taken to make room."""
        r = self.renderer
        if (r.width, r.height) != (self.width, self.height):
            raise ValueError(f"the ring reads {self.width}x{self.height} frames, the renderer draws "
                             f"{r.width}x{r.height}")
        slot = self._slots[self._next]
        taken = [self._take(slot)] if slot.fence is not None else []
        march = None if self.kind == "rgb8" else (lambda: r.march_texture.read_into(slot.buffers["march"]))
        with drawn(r, scene, at_nearest=march) as colour:
            if self.kind == "rgb8":
                self._pack_rgb8(colour, slot.buffers["rgb"])
            else:
                colour.read_into(slot.buffers["colour"])
        slot.meta = {"timings_ms": dict(getattr(r, "last_timings_ms", {})),
                     "de_evaluations": dict(r.counter.counts) if r.counter else {},
                     "de_iterations": dict(r.counter.iterations) if r.counter else {}}
        slot.tag = tag
        slot.fence = self._gl["glFenceSync"](GL_SYNC_GPU_COMMANDS_COMPLETE, 0)
        self._next = (self._next + 1) % len(self._slots)
        return taken

    def _pack_rgb8(self, colour: moderngl.Texture, out: moderngl.Buffer) -> None:
        glo = self._pack.glo
        words = math.ceil(self.width * self.height / 4)           # invocations: 4 pixels each
        row = _ROW_GROUPS * _LOCAL_SIZE
        colour.bind_to_image(0, read=True, write=False)
        out.bind_to_storage_buffer(_PACKED_BINDING)
        glo["uSize"].value = (self.width, self.height)
        glo["uRowInvocations"].value = row
        glo.run(min(_ROW_GROUPS, math.ceil(words / _LOCAL_SIZE)), math.ceil(words / row))
        self.ctx.memory_barrier(moderngl.BUFFER_UPDATE_BARRIER_BIT)   # the writes visible to the mapping

    # -- the CPU's side -----------------------------------------------------------------------------
    def _wait(self, slot: _Slot) -> None:
        wait = self._gl["glClientWaitSync"]
        while (status := wait(slot.fence, GL_SYNC_FLUSH_COMMANDS_BIT, _WAIT_NS)) == GL_TIMEOUT_EXPIRED:
            pass
        self._gl["glDeleteSync"](slot.fence)
        slot.fence = None
        if status == GL_WAIT_FAILED:
            raise RuntimeError("glClientWaitSync failed on a read-back fence")

    def _take(self, slot: _Slot):
        self._wait(slot)
        h, w = self.height, self.width
        if self.kind == "rgb8":
            pixels = self._allocate((h, w, 3))
            slot.buffers["rgb"].read_into(pixels, size=pixels.nbytes)
            return slot.tag, pixels
        colour = np.empty((h, w, 4), np.float32)
        march = np.empty((h, w, 4), np.float32)
        slot.buffers["colour"].read_into(colour)
        slot.buffers["march"].read_into(march)
        return slot.tag, frame_of(colour, march, **slot.meta)

    def drain(self) -> list[tuple[object, object]]:
        """Every frame still in the ring, oldest first."""
        n = len(self._slots)
        order = [self._slots[(self._next + k) % n] for k in range(n)]
        return [self._take(s) for s in order if s.fence is not None]

    def release(self) -> None:
        for s in self._slots:
            if s.fence is not None:
                self._gl["glDeleteSync"](s.fence)
                s.fence = None
            s.release()
        self._slots = []


def frame_of(colour: np.ndarray, march: np.ndarray, **meta) -> Frame:
    """The Frame of a colour and a march texture's contents (H, W, 4, rows bottom-up), as
    Renderer.read() makes it: depth +inf where the march missed."""
    colour, march = colour[::-1], march[::-1]
    hit = march[..., 2] > 0.5
    depth = np.where(hit, march[..., 0], np.inf).astype("f4")
    return Frame(color=np.ascontiguousarray(colour), depth=np.ascontiguousarray(depth),
                 steps=np.ascontiguousarray(march[..., 1]), **meta)
