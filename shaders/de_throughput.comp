#version 430
// The ceiling: DE evaluations per second when the GPU does nothing else. Each invocation evaluates
// the DE at SAMPLES points and keeps a sum (so that no evaluation is optimised away).
// COHERENT: the invocations of a work group evaluate neighbouring points, so their orbits escape
// after the same number of iterations (no divergence); otherwise every invocation takes its own
// point in the ball of radius 1.3 around the bulb (divergent iteration counts, as at a silhouette).
// SATURATED: coherent points with |c| < 0.22, whose Mandelbulb orbits never escape for any power
// p >= 2 (if |z| <= 1/2 and |c| <= 1/4 then |z^p + c| <= 2^-p + 1/4 <= 1/2, and z_0 = c): every
// evaluation runs all its iterations, so the cost of an evaluation's set-up and log is spread over the most iterations.
// That is the best iterations per second this DE build can reach: the ceiling a frame compares with.
// With COUNT_DE_EVALUATIONS each invocation stores the iterations of the fractal's map its
// evaluations took instead, so that the ceiling can be given in iterations per second.

layout(local_size_x = 64) in;

#include "fractal.glsl"

layout(std430, binding = 0) writeonly buffer Sums { float sums[]; };

// A hash to [0, 1)^3 (PCG-style integer mixing): reproducible pseudo-random points.
vec3 hash3(uint n) {
    uvec3 v = uvec3(n, n * 1664525u + 1013904223u, n ^ 0x9E3779B9u);
    v = v * 1664525u + 1013904223u;
    v.x += v.y * v.z; v.y += v.z * v.x; v.z += v.x * v.y;
    v ^= v >> 16u;
    v.x += v.y * v.z; v.y += v.z * v.x; v.z += v.x * v.y;
    return vec3(v & 0xFFFFFFu) / float(0x1000000);
}

void main() {
    // work groups in rows of gl_NumWorkGroups.x (a GL implementation may cap a dispatch's x at 65535)
    uint group = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    uint id = group * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
    float sum = 0.0;
    for (int k = 0; k < SAMPLES; k++) {
#if defined(SATURATED)
        vec3 p = (hash3(group * uint(SAMPLES) + uint(k)) * 2.0 - 1.0) * 0.12
                 + 1e-4 * vec3(gl_LocalInvocationID.x);
#elif defined(COHERENT)
        vec3 p = (hash3(group * uint(SAMPLES) + uint(k)) * 2.0 - 1.0) * 1.3
                 + 1e-4 * vec3(gl_LocalInvocationID.x);
#else
        vec3 p = (hash3(id * uint(SAMPLES) + uint(k)) * 2.0 - 1.0) * 1.3;
#endif
        sum += float(DE(p));
    }
#ifdef COUNT_DE_EVALUATIONS
    sums[id] = float(gDEIterations);   // the counting dispatch: the map's iterations (exact below 2^24)
#else
    sums[id] = sum;
#endif
}
