// The march of a hard shadow ray: march()'s contract (a ray that leaves at tEnd returns with t past
// it, which shade.glsl's bundle jumps rely on). Requires: march.glsl.
// A double build with SHADOW_FLOAT_TAIL (ulps) marches in double only while the hit threshold
// alpha t is within SHADOW_FLOAT_TAIL float ulps of |origin|, then in float with DEFloat
// (fractals/mandelbulb.glsl): past that point a float position's rounding, an ulp of |origin|, is
// a thousandth of the threshold (docs/double-precision.md).

#if defined(PRECISION_DOUBLE) && defined(SHADOW_FLOAT_TAIL)
// march() in float with DEFloat, from parameter t along origin + t dir.
bool marchFloat(vec3 origin, vec3 dir, float tEnd, float alpha, int maxSteps,
                inout float t, inout int steps, out float d) {
    d = 0.0;
    while (steps < maxSteps) {
        d = DEFloat(origin + t * dir);
        steps++;
        if (d < alpha * t) return true;
        t += d;
        if (t > tEnd) return false;
    }
    return false;
}
#endif

bool marchShadow(real3 origin, vec3 dir, float tEnd, float alpha, int maxSteps,
                 inout rayReal t, inout int steps, out real d) {
#if defined(PRECISION_DOUBLE) && defined(SHADOW_FLOAT_TAIL)
    float tFloat = float(SHADOW_FLOAT_TAIL) * FLOAT_EPSILON * max(1.0, float(length(origin))) / alpha;
    if (t < tFloat) {
        if (march(origin, dir, min(tEnd, tFloat), alpha, maxSteps, t, steps, d)) return true;
        if (steps >= maxSteps || t > tEnd) return false;   // out of steps, or left (t past tEnd)
    }
    float tf = float(t), df;
    bool hit = marchFloat(vec3(origin), dir, tEnd, alpha, maxSteps, tf, steps, df);
    t = rayReal(tf);
    d = real(df);
    return hit;
#else
    return march(origin, dir, tEnd, alpha, maxSteps, t, steps, d);
#endif
}
