"""The selected fractal's DE on a regular grid, one z-slab at a time (shaders/mesh_sample.comp): the
mesh export's sampler. One slab of nx x ny floats lives on the GPU and one comes back per call, so a
caller that keeps two slabs holds O(N^2) memory whatever the grid's depth. And the orbit trap's colour
at a mesh's vertices (shaders/mesh_colour.comp)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.gpu.program import Program
from app.gpu.shaders import SHADER_DIR
from app.gpu.specialisation import de_defines
from app.model import fractals
from app.model.parameters import uniform_values
from app.model.params import Scene

#: shaders/mesh_sample.comp's work group (8 x 8)
GROUP = 8
#: points per dispatch of shaders/mesh_colour.comp (64 a work group, well below 65535 groups)
COLOUR_CHUNK = 1 << 20


class SlabSampler:
    """DE at origin + step * (i, j, k) for i < nx, j < ny, one slab k per `slab(k)` call, as the
    render passes compute it (the scene's fractal, its parameters and their specialisation)."""

    def __init__(self, ctx, scene: Scene, origin, step: float, nx: int, ny: int, shader_dir=SHADER_DIR):
        self.ctx, self.nx, self.ny = ctx, int(nx), int(ny)
        self.program = Program(ctx, {"compute_shader": "mesh_sample.comp"},
                               {**de_defines(scene), "FRACTAL": scene.fractal}, Path(shader_dir))
        prog = self.program.glo
        uniforms = {**uniform_values(scene.params), **fractals.radii(scene.fractal, scene.params),
                    "uOrigin": tuple(float(x) for x in origin), "uStep": float(step), "uSize": (self.nx, self.ny)}
        for name, value in uniforms.items():
            if name in prog:            # a specialised build compiles some of them in
                prog[name].value = value
        self.buffer = ctx.buffer(reserve=4 * self.nx * self.ny)

    def slab(self, k: int) -> np.ndarray:
        """Slab k's DEs as float32 (nx, ny): [i, j] is the sample at origin + step * (i, j, k)."""
        self.program.glo["uSlab"].value = int(k)
        self.buffer.bind_to_storage_buffer(0)
        self.program.glo.run((self.nx + GROUP - 1) // GROUP, (self.ny + GROUP - 1) // GROUP)
        return np.frombuffer(self.buffer.read(), "f4").reshape(self.ny, self.nx).T.copy()

    def release(self) -> None:
        self.buffer.release()
        self.program.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


class AlbedoSampler:
    """The artist look's orbit-trap albedo (linear RGB in (0, 1], float32 (n, 3)) at points (n, 3), as the
    render passes colour a hit there (shaders/orbit_trap.glsl): one program for any number of calls."""

    def __init__(self, ctx, scene: Scene, shader_dir=SHADER_DIR):
        self.ctx = ctx
        self.program = Program(ctx, {"compute_shader": "mesh_colour.comp"},
                               {**de_defines(scene), "FRACTAL": scene.fractal, "ORBIT_TRAP_COLOUR": True},
                               Path(shader_dir))
        prog = self.program.glo
        for name, value in {**uniform_values(scene.params), **fractals.radii(scene.fractal, scene.params)}.items():
            if name in prog:
                prog[name].value = value
        self.inp = ctx.buffer(reserve=16 * COLOUR_CHUNK)
        self.res = ctx.buffer(reserve=16 * COLOUR_CHUNK)

    def __call__(self, points) -> np.ndarray:
        prog = self.program.glo
        points = np.asarray(points)
        out = np.empty((len(points), 3), "f4")
        self.inp.bind_to_storage_buffer(0)
        self.res.bind_to_storage_buffer(1)
        for start in range(0, len(points), COLOUR_CHUNK):
            chunk = np.zeros((min(COLOUR_CHUNK, len(points) - start), 4), "f4")
            chunk[:, :3] = points[start:start + len(chunk)]
            self.inp.write(chunk.tobytes())
            prog["uCount"].value = len(chunk)
            prog.run((len(chunk) + 63) // 64)
            read = np.frombuffer(self.res.read(size=16 * len(chunk)), "f4").reshape(-1, 4)
            out[start:start + len(chunk)] = read[:, :3]
        return out

    def release(self) -> None:
        self.inp.release()
        self.res.release()
        self.program.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
