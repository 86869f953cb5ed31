// Relaxed sphere tracing for march() (MARCH_RELAXATION; docs/march-variants.md derives why it
// never steps across the set where the plain march does not):
//   1: over-relaxation with fallback (Keinert et al. 2014, "Enhanced Sphere Tracing"): steps of
//      omega x DE while consecutive balls overlap; at the first pair that does not, the failed
//      evaluation is dropped, the march goes on from the last accepted point with plain steps.
//   2: automatic step relaxation (Ban and Valasek 2023): the step is 2 r / (1 - m), where m is an
//      exponential average of the DE's slope along the ray, the step at which the next ball would
//      just touch this one if the DE were linear; a failed overlap drops the evaluation, takes one
//      plain step and starts the average again.
// A step z from the accepted point t (ball radius r) to T (ball radius R) is accepted only if
// z <= r + R with R >= 0: then the two balls cover [t, T], so the segment holds no point of the
// set. R <= 0 (T inside) never covers a relaxed step, and a plain step (z = r) is always accepted,
// exactly as the plain march takes it.
// Requires: float DE(vec3): float builds only (the renderer marches plain steps in double).

#ifdef PRECISION_DOUBLE
#error the relaxed step rules (MARCH_RELAXATION) are float only
#endif

#ifndef RELAXATION_OMEGA
#define RELAXATION_OMEGA 1.2       // Keinert's over-relaxation factor
#endif
#ifndef RELAXATION_SLOPE_WEIGHT
#define RELAXATION_SLOPE_WEIGHT 0.3   // Ban-Valasek: weight of the newest slope in the average
#endif
#ifndef RELAXATION_OMEGA_MAX
#define RELAXATION_OMEGA_MAX 4.0   // Ban-Valasek: cap on 2 / (1 - m); Listing 2.1's DE is not 1-Lipschitz
#endif

// Step length from the accepted point with ball radius r; `relax` is omega (1) or the slope m (2).
float relaxedStep(float r, float relax) {
#if MARCH_RELAXATION == 1
    return relax * r;
#else
    float omega = relax < 1.0 ? 2.0 / (1.0 - relax) : RELAXATION_OMEGA_MAX;
    return r * clamp(omega, 1.0, RELAXATION_OMEGA_MAX);
#endif
}

// The best candidate of the running relaxed march, for exhausted_best.glsl (EXHAUSTED_BEST): the
// evaluated point of smallest DE / t in (0, gCandidateEnd], as the plain march keeps it there.
// gCandidateEnd < 0 (the default) keeps none. gExhaustedEnd: where a march that ran out of steps
// would have gone next (its last accepted point plus a plain step), as the plain march's t ends.
float gCandidateEnd = -1.0, gBestT = -1.0, gBestD = 0.0, gBestRatio = 3.0e38, gExhaustedEnd = 0.0;

void relaxedCandidate(float t, float d) {
    if (t > 0.0 && t <= gCandidateEnd && d < gBestRatio * t) {
        gBestRatio = d / t;
        gBestT = t;
        gBestD = d;
    }
}

// Same contract as march() in march.glsl.
bool marchRelaxed(vec3 origin, vec3 dir, float tEnd, float alpha, int maxSteps,
                  inout float t, inout int steps, out float d) {
    d = 0.0;
    if (steps >= maxSteps) return false;
    float r = DE(origin + t * dir);
    steps++;
    if (r < alpha * t) { d = r; return true; }
    relaxedCandidate(t, r);
#if MARCH_RELAXATION == 1
    float relax = RELAXATION_OMEGA;
#else
    float relax = -1.0;            // slope -1: a plain step (2 / (1 - m) = 1)
#endif
    float z = relaxedStep(r, relax);
    while (steps < maxSteps) {
        if (t + r > tEnd) { t += r; return false; }   // even the plain step leaves: a miss, t past tEnd as in march()
        float T = t + z;
        float R = DE(origin + T * dir);
        steps++;
        if (R >= alpha * T) relaxedCandidate(T, R);   // an evaluated point that is no hit
        if (z <= r + max(R, 0.0)) {          // the balls overlap: [t, T] is clear, accept T
#if MARCH_RELAXATION == 2
            if (z > 0.0) relax = mix(relax, (R - r) / z, RELAXATION_SLOPE_WEIGHT);
#endif
            t = T;
            r = R;
            if (r < alpha * t) { d = r; return true; }
        } else {                             // a gap between the balls: plain step from t next
#if MARCH_RELAXATION == 1
            relax = 1.0;                     // and from then on (Keinert's fallback)
#else
            relax = -1.0;
#endif
            z = r;
            continue;
        }
        z = relaxedStep(r, relax);
    }
    gExhaustedEnd = t + r;
    return false;
}
