#version 430
// DE at arbitrary points, exactly as the render passes evaluate it: for tests that compare the
// shader's DE with app/reference/de.py, and for callers that want the GPU's own value at one point.

layout(local_size_x = 64) in;

#include "fractal.glsl"

layout(std430, binding = 0) readonly buffer Points { vec4 points[]; };   // xyz used
layout(std430, binding = 1) writeonly buffer Distances { float distances[]; };
uniform int uCount;

void main() {
    int i = int(gl_GlobalInvocationID.x);
    if (i < uCount) distances[i] = float(DE(points[i].xyz));
}
