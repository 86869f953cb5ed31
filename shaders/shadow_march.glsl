// Light 0's hard shadow ray: the sphere-tracing loop from `origin` toward the light (hooks: the
// shadow bundles' skips where pass 3 has them), t from 0, the shadow ray's own step budget.
// A double build with SHADOW_FLOAT_TAIL (ulps) marches in double only while the hit threshold
// alpha t is within SHADOW_FLOAT_TAIL float ulps of |origin|, then in float with DEFloat
// (fractals/mandelbulb.glsl, sphereTraceFloat in march.glsl): past that point a float position's
// rounding, an ulp of |origin|, is a thousandth of the threshold (docs/double-precision.md).
// Requires: march.glsl.

// tStop: where the march stopped (the hit's parameter where it hit).
bool marchShadow(real3 origin, vec3 dir, float tEnd, float alpha, int maxSteps, int hooks, inout MarchHooks h,
                 out float tStop) {
    rayReal t = 0.0;
    int steps = 0;
    real d;
#if defined(PRECISION_DOUBLE) && defined(SHADOW_FLOAT_TAIL)
    float tFloat = float(SHADOW_FLOAT_TAIL) * FLOAT_EPSILON * max(1.0, float(length(origin))) / alpha;
    bool hit = sphereTrace(origin, dir, min(tEnd, tFloat), alpha, maxSteps, hooks, h, t, steps, d);
    tStop = float(t);
    if (hit) return true;
    if (steps >= maxSteps || t > tEnd) return false;   // out of steps, or left (t past tEnd)
    float tf = float(t), df;
    hit = sphereTraceFloat(vec3(origin), dir, tEnd, alpha, maxSteps, hooks, h, tf, steps, df);
    tStop = tf;
    return hit;
#else
    bool hit = sphereTrace(origin, dir, tEnd, alpha, maxSteps, hooks, h, t, steps, d);
    tStop = float(t);
    return hit;
#endif
}
