// Light 1's shadow with a penumbra (SOFT_SHADOWS): the hard shadow's march (same steps, same hit
// test DE < alpha t, same end) that also keeps the darkest penumbra term on the way, Quilez's
// k d / t: the DE sphere's angular radius seen from the shaded point, in units of 1/k. It is 0
// where the hard shadow is and grows out of its edge (an outer penumbra). Quilez's improved
// variant (closest approach between consecutive spheres) was checked against the dense minimum of
// k DE / t and is further off for this DE (docs/soft-shadows.md), so the plain term is used.
// Provides: float softShadow(...) in [0, 1], 0 where the hard shadow is 0.
// Requires: DE, precision.glsl (real3).

#ifdef SOFT_SHADOWS
#include "shadow_hint.glsl"
uniform float uPenumbra;   // k: penumbra sharpness (larger is harder; the hard shadow is k -> inf)

// skips.xy and skips.zw are parts of the ray known clear (shadow bundles, shade.glsl's ShadowHint):
// the march jumps over them, spending none of its steps there, and takes their smallest DE / distance
// into the penumbra.
float softShadow(real3 origin, vec3 dir, float tEnd, float alpha, int maxSteps, vec4 skips, ShadowHint hint) {
    float result = 1.0;
    float t = 0.0;
    for (int steps = 0; steps < maxSteps; steps++) {
        float d = float(DE(origin + t * dir));   // real: float, or double (PRECISION_DOUBLE)
        if (d < alpha * t) return 0.0;                     // the hard shadow's hit
        result = min(result, uPenumbra * d / max(t, 1e-6));
        t += d;
        for (int k = 0; k < 2; k++) {
            vec2 skip = k == 0 ? skips.xy : skips.zw;
            if (t >= skip.x && t < skip.y) {
                t = skip.y;
                result = min(result, uPenumbra * hint.ratio[k]);
            }
        }
        if (t > tEnd) break;
    }
    result = clamp(result, 0.0, 1.0);
    return result * result * (3.0 - 2.0 * result);        // smoothstep: no visible edge of the penumbra
}
#endif
