#version 430
// The latency of one DE evaluation: one warp alone on the GPU, each invocation evaluating the DE
// CHAIN times in a row, each point depending on the last result (the way a march's next point
// depends on its last DE), so that nothing overlaps. A march's steps are such a chain, and a pass
// lasts at least its longest chain: this is the time per link.
// SATURATED: points with |c| < 0.12 whose orbits never escape (de_throughput.comp), every
// evaluation runs all its iterations; otherwise points at |c| = 1.1 on the x axis, which leave the
// bailout ball after one or two. Two chains give the time per evaluation and per iteration.
// With COUNT_DE_EVALUATIONS each invocation stores the iterations its evaluations took instead.

layout(local_size_x = 32) in;

#include "fractal.glsl"

layout(std430, binding = 0) writeonly buffer Sums { float sums[]; };

void main() {
    uint lane = gl_LocalInvocationID.x;
#ifdef SATURATED
    vec3 p0 = vec3(0.05, -0.04, 0.03) + 1e-3 * vec3(lane);
#else
    vec3 p0 = vec3(1.1, 1e-3 * float(lane), 0.0);
#endif
    vec3 p = p0;
    float sum = 0.0;
    for (int k = 0; k < CHAIN; k++) {
        float d = float(DE(p));
        sum += d;
        p = p0 + vec3(1e-30 * d);   // the next point waits for this evaluation
    }
#ifdef COUNT_DE_EVALUATIONS
    sums[lane] = float(gDEIterations);
#else
    sums[lane] = sum;
#endif
}
