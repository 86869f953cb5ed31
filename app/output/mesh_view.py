"""A mesh file as a mesh viewer shows it, rasterised headless on the GPU: the picture in docs/rendering/mesh.md.

    python -m app.output.mesh_view MESH OUT.png [--size PIXELS]

The triangles (trimesh reads the file) are drawn with a depth buffer and 4x multisampling from a camera up
and to the side of the mesh's bounding box, z up, lit by a light from over the viewer's shoulder (Lambert
with an ambient term) times the vertex colours where the file has them (PLY's sRGB bytes, decoded to linear
for the lighting), else a light grey; the image is sRGB-encoded. It shows the mesh, not the renderer: faceted
where the grid is coarse, with whatever dust a file without --largest holds.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from app.model.camera import basis

VERTEX = """
#version 430
in vec3 position;
in vec3 normal;
in vec3 colour;
uniform mat4 uViewProjection;
out vec3 vNormal;
out vec3 vColour;
void main() {
    gl_Position = uViewProjection * vec4(position, 1.0);
    vNormal = normal;
    vColour = colour;
}
"""
FRAGMENT = """
#version 430
in vec3 vNormal;
in vec3 vColour;
uniform vec3 uLight;
out vec4 fragColour;
void main() {
    vec3 n = normalize(vNormal);
    float lambert = max(dot(n, uLight), 0.0);
    vec3 linear = vColour * (0.18 + 0.82 * lambert);
    fragColour = vec4(linear, 1.0);
}
"""
#: the viewer's direction from the box's centre (x, y, z), in units of the box's radius
VIEW = (0.9, -2.3, 1.4)
FOV_DEGREES = 35.0
GREY = 0.62                       # linear albedo of a mesh without colours
BACKGROUND = (0.93, 0.93, 0.92)   # linear


def _srgb_to_linear(c: np.ndarray) -> np.ndarray:
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _linear_to_srgb(c: np.ndarray) -> np.ndarray:
    return np.where(c >= 0.0031308, 1.055 * np.maximum(c, 0.0031308) ** (1 / 2.4) - 0.055, 12.92 * c)


def view_projection(centre: np.ndarray, radius: float, aspect: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """OpenGL's clip matrix of a camera at VIEW from the centre looking at it, and its forward direction."""
    eye = centre + radius * np.asarray(VIEW)
    f, r, u = basis(eye, centre, (0.0, 0.0, 1.0))
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = r, u, -f
    view[:3, 3] = -view[:3, :3] @ eye
    distance = float(np.linalg.norm(eye - centre))
    near, far = distance - 1.5 * radius, distance + 1.5 * radius
    t = 1.0 / np.tan(np.radians(FOV_DEGREES) / 2)
    proj = np.zeros((4, 4))
    proj[0, 0], proj[1, 1] = t / aspect, t
    proj[2, 2], proj[2, 3] = -(far + near) / (far - near), -2 * far * near / (far - near)
    proj[3, 2] = -1.0
    return (proj @ view).astype("f4"), f


def render(ctx, mesh, size: int) -> np.ndarray:
    """sRGB bytes (size, size, 3), row 0 at the top, of the trimesh.Trimesh `mesh`."""
    colours = getattr(mesh.visual, "vertex_colors", None) if mesh.visual.kind == "vertex" else None
    albedo = (_srgb_to_linear(colours[:, :3] / 255.0) if colours is not None
              else np.full((len(mesh.vertices), 3), GREY))
    lo, hi = mesh.bounds
    centre, radius = (lo + hi) / 2, float(np.linalg.norm(hi - lo) / 2)
    matrix, forward = view_projection(centre, radius)
    _, right, up = basis(centre + radius * np.asarray(VIEW), centre, (0.0, 0.0, 1.0))
    light = -forward + 0.6 * up - 0.5 * right
    data = np.hstack([mesh.vertices, mesh.vertex_normals, albedo]).astype("f4")
    program = ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
    program["uViewProjection"].write(matrix.T.tobytes())
    program["uLight"].value = tuple(light / np.linalg.norm(light))
    vbo = ctx.buffer(data.tobytes())
    ibo = ctx.buffer(np.ascontiguousarray(mesh.faces, dtype="u4").tobytes())
    vao = ctx.vertex_array(program, [(vbo, "3f 3f 3f", "position", "normal", "colour")], index_buffer=ibo,
                           index_element_size=4)
    samples = ctx.framebuffer([ctx.renderbuffer((size, size), 4, samples=4, dtype="f4")],
                              ctx.depth_renderbuffer((size, size), samples=4))
    resolved = ctx.framebuffer([ctx.renderbuffer((size, size), 4, dtype="f4")])
    try:
        samples.use()
        ctx.enable(ctx.DEPTH_TEST)
        samples.clear(*BACKGROUND, 1.0, depth=1.0)
        vao.render()
        ctx.copy_framebuffer(resolved, samples)
        pixels = np.frombuffer(resolved.read(components=4, dtype="f4"), "f4").reshape(size, size, 4)[::-1, :, :3]
    finally:
        for obj in (vao, vbo, ibo, program, samples, resolved):
            obj.release()
        ctx.disable(ctx.DEPTH_TEST)
    return np.round(255 * np.clip(_linear_to_srgb(pixels), 0, 1)).astype(np.uint8)


def write_view(mesh_path, png_path, size: int = 560, ctx=None) -> Path:
    """The picture of the mesh file `mesh_path` into `png_path` (size x size)."""
    import trimesh

    from app.gpu.context import headless_context
    from app.output.images import write_png

    mesh = trimesh.load(mesh_path, force="mesh", process=False)
    own = ctx is None
    ctx = ctx or headless_context()
    try:
        pixels = render(ctx, mesh, size)
    finally:
        if own:
            ctx.release()
    return write_png(np.ascontiguousarray(pixels, np.uint8), png_path)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m app.output.mesh_view", description=__doc__.splitlines()[0])
    p.add_argument("mesh", help="a mesh file trimesh reads (.ply, .stl, .glb, .obj)")
    p.add_argument("out", help="the PNG to write")
    p.add_argument("--size", type=int, default=560, help="its width and height in pixels (default 560)")
    args = p.parse_args(argv)
    print(f"wrote {write_view(args.mesh, args.out, args.size)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
