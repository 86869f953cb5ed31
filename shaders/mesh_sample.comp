#version 430
// The selected fractal's DE on one z-slab of a regular grid (app/gpu/slab_sampler.py): sample (i, j)
// of slab k lies at uOrigin + uStep * (i, j, k); distances[j * uSize.x + i] holds its DE. A mesh
// export (app/output/mesh.py) reads the slabs back one at a time, so memory stays O(N^2).

layout(local_size_x = 8, local_size_y = 8) in;

#include "fractal.glsl"

layout(std430, binding = 0) writeonly buffer Distances { float distances[]; };
uniform vec3 uOrigin;
uniform float uStep;
uniform int uSlab;
uniform ivec2 uSize;

void main() {
    ivec2 ij = ivec2(gl_GlobalInvocationID.xy);
    if (ij.x >= uSize.x || ij.y >= uSize.y) return;
    vec3 pos = uOrigin + uStep * vec3(ij, float(uSlab));
    distances[ij.y * uSize.x + ij.x] = float(DE(real3(pos)));
}
