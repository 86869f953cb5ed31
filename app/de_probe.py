"""The shader's DE (shaders/de.glsl) evaluated on the GPU at given points, via shaders/de_probe.comp."""

from __future__ import annotations

import numpy as np

from .params import RenderParams, bound_radius
from .shaders import SHADER_DIR, load


def gpu_de(ctx, points, params: RenderParams, shader_dir=SHADER_DIR) -> np.ndarray:
    pts = np.zeros((len(points), 4), dtype="f4")
    pts[:, :3] = points
    prog = ctx.compute_shader(load("de_probe.comp", shader_dir=shader_dir).text)
    R = bound_radius(params.power)
    for name, value in {"uPower": params.power, "uIterations": params.iterations, "uBailout": params.bailout,
                        "uBoundRadius": R, "uFarRadius": min(2 * R, params.bailout), "uCount": len(pts)}.items():
        prog[name].value = value
    inp, out = ctx.buffer(pts.tobytes()), ctx.buffer(reserve=max(4, 4 * len(pts)))
    try:
        inp.bind_to_storage_buffer(0)
        out.bind_to_storage_buffer(1)
        prog.run((len(pts) + 63) // 64)
        return np.frombuffer(out.read(), "f4")[:len(pts)].copy()
    finally:
        for obj in (inp, out, prog):
            obj.release()
