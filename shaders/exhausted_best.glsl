// The view ray's march with EXHAUSTED_BEST: a ray that runs out of steps inside its hit region shows
// a hit at its best candidate, the evaluated point of smallest DE / t (Keinert et al., "Enhanced
// Sphere Tracing", 2014), instead of a miss. An exhausted ray has crept along the surface for its
// last steps, so it is near the bulb; where it stops depends on where its march began (accel and
// classic stop at different places), but the smallest DE / t along the way hardly does.
// A ray that leaves the hit region (t > tEnd) is a miss as before.
// Requires: fractal.glsl, march.glsl (the loop's MARCH_CANDIDATE hook). Origin and d are real, t
// rayReal (precision.glsl), as in march(); the candidate test is float (a ratio of quantities
// relative to t).

// Pass 1 hands pass 2 an exhausted primary ray's candidate as ring 0 with this many steps spent
// (accel_pass1.comp): one more than any march spends, so that it is told from a ring that rode to
// the end of the steps. Such a ring is shown where it rode to if its primary ray ran out
// (march_pixel.glsl), else it has no step left and misses, as before.
#define EXHAUSTED_CANDIDATE_STEPS(maxSteps) ((maxSteps) + 1)

// As march(), and where the steps run out: t = the best candidate, d = its DE, true. Candidates and
// running out count only inside the ray's hit region (hitRegionRadius): beyond it no point can pass
// the hit test, and DISABLE_BOUNDING_SKIP's farther tEnd then leaves the image as it is. Pass 1's
// candidate (steps = EXHAUSTED_CANDIDATE_STEPS) is shown where it is, with one evaluation for its DE.
bool marchBestCandidate(real3 origin, vec3 dir, float tEnd, float alpha, int maxSteps,
                        inout rayReal t, inout int steps, out real d) {
    if (steps == EXHAUSTED_CANDIDATE_STEPS(maxSteps)) {
        steps = maxSteps;
        d = DE(origin + t * dir);
        return true;
    }
    float tRegionIn, tRegionEnd;
    vec3 o = vec3(origin);
    if (!ballInterval(o, dir, hitRegionRadius(o, alpha), tRegionIn, tRegionEnd)) tRegionEnd = -1.0;
    MarchHooks h = NO_HOOKS;
    h.candidateEnd = tRegionEnd;
    if (sphereTrace(origin, dir, tEnd, alpha, maxSteps, MARCH_CANDIDATE, h, t, steps, d)) return true;
    // left (t past tEnd), no candidate, or out of steps beyond the region: a miss
    if (t > tEnd || h.bestT < 0.0 || t > tRegionEnd) return false;
    t = h.bestT;
    d = h.bestD;
    return true;
}
