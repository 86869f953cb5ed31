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


class _SceneCompute:
    """A compute program of the scene's fractal, its parameters set (those a specialised build did not
    compile in), and the buffers it owns; released with them, or as a context manager."""

    def __init__(self, ctx, scene: Scene, shader: str, defines: dict, uniforms: dict, shader_dir):
        self.ctx = ctx
        self.program = Program(ctx, {"compute_shader": shader},
                               {**de_defines(scene), "FRACTAL": scene.fractal, **defines}, Path(shader_dir))
        prog = self.program.glo
        for name, value in {**uniform_values(scene.params), **fractals.radii(scene.fractal, scene.params),
                            **uniforms}.items():
            if name in prog:
                prog[name].value = value
        self.buffers = []

    def buffer(self, size: int):
        self.buffers.append(self.ctx.buffer(reserve=size))
        return self.buffers[-1]

    def release(self) -> None:
        for b in self.buffers:
            b.release()
        self.program.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


class SlabSampler(_SceneCompute):
    """DE at origin + step * (i, j, k) for i < nx, j < ny, one slab k per `slab(k)` call, as the
    render passes compute it (the scene's fractal, its parameters and their specialisation)."""

    def __init__(self, ctx, scene: Scene, origin, step: float, nx: int, ny: int, shader_dir=SHADER_DIR):
        self.nx, self.ny = int(nx), int(ny)
        super().__init__(ctx, scene, "mesh_sample.comp", {},
                         {"uOrigin": tuple(float(x) for x in origin), "uStep": float(step),
                          "uSize": (self.nx, self.ny)}, shader_dir)
        self.samples = self.buffer(4 * self.nx * self.ny)

    def slab(self, k: int) -> np.ndarray:
        """Slab k's DEs as float32 (nx, ny): [i, j] is the sample at origin + step * (i, j, k)."""
        self.program.glo["uSlab"].value = int(k)
        self.samples.bind_to_storage_buffer(0)
        self.program.glo.run((self.nx + GROUP - 1) // GROUP, (self.ny + GROUP - 1) // GROUP)
        return np.frombuffer(self.samples.read(), "f4").reshape(self.ny, self.nx).T.copy()


class AlbedoSampler(_SceneCompute):
    """The artist look's orbit-trap albedo (linear RGB in (0, 1], float32 (n, 3)) at points (n, 3), as the
    render passes colour a hit there (shaders/orbit_trap.glsl): one program for any number of calls."""

    def __init__(self, ctx, scene: Scene, shader_dir=SHADER_DIR):
        super().__init__(ctx, scene, "mesh_colour.comp", {"ORBIT_TRAP_COLOUR": True}, {}, shader_dir)
        self.inp = self.buffer(16 * COLOUR_CHUNK)
        self.res = self.buffer(16 * COLOUR_CHUNK)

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
