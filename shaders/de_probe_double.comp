#version 430
// The double build's DE (PRECISION_DOUBLE) at arbitrary double points, exactly as its render passes
// evaluate it: for tests against app/reference/de.py in extended precision.

layout(local_size_x = 64) in;

#include "fractal.glsl"

layout(std430, binding = 0) readonly buffer Points { dvec4 points[]; };   // xyz used
layout(std430, binding = 1) writeonly buffer Distances { double distances[]; };
uniform int uCount;

void main() {
    int i = int(gl_GlobalInvocationID.x);
    if (i < uCount) distances[i] = DE(points[i].xyz);
}
