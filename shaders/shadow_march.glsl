// Over-relaxed march for shadow rays (SHADOW_OMEGA): march()'s contract (a ray that leaves at tEnd
// returns with t past it, which shade.glsl's bundle jumps rely on), steps of omega x DE while
// consecutive balls overlap (Keinert et al. 2014); at a gap the evaluation is dropped and a plain
// step taken from the last accepted point, after which omega is tried again.
// Requires: march.glsl. Float builds only.

bool marchShadow(real3 origin, vec3 dir, float tEnd, float alpha, int maxSteps,
                 inout rayReal t, inout int steps, out real d) {
#if defined(SHADOW_OMEGA) && !defined(PRECISION_DOUBLE)
    d = 0.0;
    if (steps >= maxSteps) return false;
    float r = DE(origin + t * dir);
    steps++;
    if (r < alpha * t) { d = r; return true; }
    float z = SHADOW_OMEGA * r;
    while (steps < maxSteps) {
        if (t + r > tEnd) { t += r; return false; }   // as march(): t past tEnd on the way out
        float T = t + z;
        float R = DE(origin + T * dir);
        steps++;
        if (z <= r + max(R, 0.0)) {
            t = T;
            r = R;
            if (r < alpha * t) { d = r; return true; }
            z = SHADOW_OMEGA * r;
        } else {
            z = r;
        }
    }
    return false;
#else
    return march(origin, dir, tEnd, alpha, maxSteps, t, steps, d);
#endif
}
