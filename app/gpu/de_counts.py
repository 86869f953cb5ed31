"""DE evaluations per pass, counted on the GPU (benchmark builds with COUNT_DE_EVALUATIONS).

shaders/de_counter.glsl stores each invocation's count and the fractal map's iterations within those
evaluations in its own slot (a pixel, or a block in pass 1): plain stores, no atomics. Pixels outnumber pass 1's blocks, so one slot per pixel serves every
pass; the buffer is cleared before a pass and summed after it.
"""

from __future__ import annotations

import moderngl
import numpy as np


class DECounter:
    def __init__(self, ctx: moderngl.Context, width: int, height: int):
        self.ctx = ctx
        self.keep_slots = False   # True: slots[name] keeps each slot's (evaluations, iterations)
        self.slots: dict[str, np.ndarray] = {}
        self.buffer = ctx.buffer(reserve=8 * width * height)      # (evaluations, iterations) per slot
        self.counts: dict[str, int] = {}
        self.iterations: dict[str, int] = {}

    def begin_frame(self) -> None:
        self.counts, self.iterations, self.slots = {}, {}, {}

    def begin(self, name: str) -> None:
        self.buffer.clear()
        self.buffer.bind_to_storage_buffer(1)

    def end(self, name: str) -> None:
        self.ctx.memory_barrier(moderngl.BUFFER_UPDATE_BARRIER_BIT)   # shader writes -> read
        slots = np.frombuffer(self.buffer.read(), "u4").reshape(-1, 2)
        self.counts[name] = int(slots[:, 0].sum(dtype=np.uint64))
        self.iterations[name] = int(slots[:, 1].sum(dtype=np.uint64))
        if self.keep_slots:
            self.slots[name] = slots.copy()

    def release(self) -> None:
        self.buffer.release()
