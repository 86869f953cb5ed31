// HIT_REFINE: where a view ray hit, march on to the surface proper. The hit test DE < alpha t
// (Eq. 5.4) decides whether a ray hits; the point where it stops lies anywhere inside that shell of
// thickness ~ alpha t, and where depends on where the march began (accel's pixels begin at their
// ring's riding distance, classic's at the eye). The normal (a pixel's footprint across) turns with
// that point, so accel and classic shaded the same surface differently. Marching on until
// DE < alpha t / HIT_REFINE_DIVISOR (256), at most HIT_REFINE_STEPS (64) more evaluations, brings both to within
// that thinner shell of the same surface point: the march with the finer threshold, for hit rays only.
// A ray that grazed a feature (its DE grows again) marches on past it, as the finer march would, to
// the surface behind; one that does not get there within the steps keeps its best candidate, the
// point of smallest DE / t on the way, the hit itself included (the loop's MARCH_CANDIDATE hook, as
// exhausted_best.glsl keeps it). docs/ao.md measures it.
// Requires: fractal.glsl, march.glsl. Origin and d are real, t rayReal (precision.glsl), as in march().

const int   HIT_REFINE_STEPS = 64;
const float HIT_REFINE_DIVISOR = 256.0;

// t, d: the hit's ray parameter and its DE on entry; the refined ones on return. The step count is
// left alone (it is the march's, which Eq. 5.1 and the benchmarks count).
void refineHit(real3 origin, vec3 dir, float alpha, inout rayReal t, inout real d) {
    float fineAlpha = alpha / HIT_REFINE_DIVISOR;   // a power of two: alpha t / 256 exactly
    if (d <= 0.0 || isHit(d, fineAlpha, t)) return;   // inside the set, or close enough
    MarchHooks h = NO_HOOKS;
    h.candidateEnd = 3.0e38;   // no region: the ray has hit already
    h.bestRatio = float(d / t);
    h.bestT = t;
    h.bestD = d;
    t += rayReal(d);
    int steps = 0;
    if (!sphereTrace(origin, dir, 3.0e38, fineAlpha, HIT_REFINE_STEPS, MARCH_CANDIDATE, h, t, steps, d)) {
        t = h.bestT;
        d = h.bestD;
    }
}
