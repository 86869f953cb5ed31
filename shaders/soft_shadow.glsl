// Light 1's shadow with a penumbra (SOFT_SHADOWS): the hard shadow's march (same steps, same hit
// test DE < alpha t, same end) that also keeps the darkest penumbra term on the way, Quilez's
// k d / t (the loop's MARCH_PENUMBRA hook): the DE sphere's angular radius seen from the shaded point,
// in units of 1/k. It is 0 where the hard shadow is and grows out of its edge (an outer penumbra).
// Quilez's improved variant (closest approach between consecutive spheres) was checked against the
// dense minimum of k DE / t and is further off for this DE (docs/stills.md), so the plain term
// is used. The ray parameter and the DE are float, in a double build too (positions stay real).
// Provides: float softShadow(...) in [0, 1], 0 where the hard shadow is 0.
// Requires: DE, march.glsl.

#ifdef SOFT_SHADOWS
uniform float uPenumbra;   // k: penumbra sharpness (larger is harder; the hard shadow is k -> inf)

// hooks, h: the skips over parts of the ray known clear (shade.glsl), if any; the march jumps over
// them, spending none of its steps there, and takes their smallest DE / distance into the penumbra.
// h keeps what the hooks record (the shadow groups' parts, march_cover.glsl).
// tStop: where the march stopped (the hit's parameter where it hit).
float softShadow(real3 origin, vec3 dir, float tEnd, float alpha, int maxSteps, int hooks, inout MarchHooks h,
                 out float tStop) {
    h.penumbraK = uPenumbra;
    h.penumbra = 1.0;
    float t = 0.0, d;
    int steps = 0;
    bool hit = sphereTraceFloatParameter(origin, dir, tEnd, alpha, maxSteps, hooks | MARCH_PENUMBRA, h, t, steps, d);
    tStop = t;
    if (hit) return 0.0;                                  // the hard shadow's hit
    float result = clamp(h.penumbra, 0.0, 1.0);
    return result * result * (3.0 - 2.0 * result);        // smoothstep: no visible edge of the penumbra
}
#endif
