// Shading (sections 5.2, 5.3): 4-tap gradient normal, three point lights of which light 0
// casts a hard shadow (SHADOWS), an ambient-occlusion factor (Eq. 5.2; ao.glsl picks the term).
// Requires: march.glsl, soft_shadow.glsl, ambientOcclusion (ao.glsl included before this file: its
// AO_ZERO_AT_MAX_STEPS turns on the black-pixel skip below). Hit points are real (precision.glsl);
// colours are float.

#include "shadow_hint.glsl"
#include "shadow_march.glsl"

uniform vec3  uLightPosition[3];   // world positions; light 0 casts the shadow
uniform vec3  uLightColor[3];
uniform float uShadowAlpha;        // SHADOW_EPSILON_ALPHA
uniform float uPixelAngle;         // pixel footprint per unit distance: 2 tan(fov/2) / height
// a shadow ray's own step budget: SHADOW_STEP_FACTOR x the view ray's (2 in float, 4 in double builds, whose deep
// zooms' rays leave the surface slowly: docs/shadow-bundles.md, "Steps")
#ifndef SHADOW_STEP_FACTOR
#define SHADOW_STEP_FACTOR 1
#endif
#define SHADOW_MAX_STEPS (SHADOW_STEP_FACTOR * uMaxSteps)

// Listing 5.2's forward difference; its centre tap n = DE(p) is pass 2's last evaluation, so 3 new
// taps. Offset e is a pixel's footprint at distance t (no finer detail is resolved there), floored
// at a few ulps of |p| (of the precision in use) so the differences stay exact.
vec3 calculateNormal(real3 p, float t, vec3 viewDir, float n) {
    real e = max(t * uPixelAngle, 4.0 * REAL_EPSILON * max(1.0, length(p)));
    real3 grad = real3(DE(p + real3(e, 0.0, 0.0)) - n,
                       DE(p + real3(0.0, e, 0.0)) - n,
                       DE(p + real3(0.0, 0.0, e)) - n);
    real len = length(grad);
    return len > 0.0 ? vec3(grad / len) : -viewDir;   // flat DE (deep inside): face the eye
}

#ifdef SHADOW_BUNDLES
const int SHADOW_HOOKS = MARCH_SKIPS;   // the shadow rays jump over the bundles' parts
#else
const int SHADOW_HOOKS = MARCH_PLAIN;
#endif

// 1 where light 0 reaches p, 0 where the fractal is in the way (a hard shadow; with SOFT_SHADOWS
// a penumbra between). The march skips what the hint knows to be clear.
float shadowCalc(real3 p, vec3 normal, float hitThreshold, ShadowHint hint) {
    vec3 toLight = vec3(uLightPosition[0] - p);
    float lightDistance = length(toLight);
    vec3 dir = toLight / lightDistance;
    real3 origin = p + normal * (2.0 * hitThreshold);  // leave the surface's epsilon shell
    float tIn, tOut;
    if (!boundingInterval(vec3(origin), dir, uShadowAlpha, tIn, tOut)) return 1.0;
    float tEnd = min(tOut, lightDistance);
    // the bundles' parts of this ray in its own parameter (the ray from origin along dir is the
    // bundles' line from p to the light, moved by origin - p); past tEnd where clear to the end
    MarchHooks h = NO_HOOKS;
    h.skipStart = hint.start * lightDistance;
    h.skipStop = hint.stop * lightDistance;
    h.skipRatio = hint.ratio;
    if (hint.stop.x >= 1.0) h.skipStop.x = tEnd + 1.0;
    if (hint.stop.y >= 1.0) h.skipStop.y = tEnd + 1.0;
#ifdef SOFT_SHADOWS
    return softShadow(origin, dir, tEnd, uShadowAlpha, SHADOW_MAX_STEPS, SHADOW_HOOKS, h);   // soft_shadow.glsl
#else
    return marchShadow(origin, dir, tEnd, uShadowAlpha, SHADOW_MAX_STEPS, SHADOW_HOOKS, h) ? 0.0 : 1.0;
#endif
}

vec3 background(vec3 dir) {
    return mix(vec3(0.02, 0.02, 0.03), vec3(0.10, 0.13, 0.20), 0.5 + 0.5 * dir.y);
}

// p = the hit point at ray parameter t, centreDE = DE(p) from pass 2, hint as in shadowCalc.
vec3 shadeHit(real3 p, vec3 viewDir, float t, int steps, float centreDE, ShadowHint hint) {
#if defined(AO_ZERO_AT_MAX_STEPS) && !defined(DISABLE_BLACK_SKIP)
    // a view ray that used every step gets AO 0: the pixel is black whatever its normal and its
    // shadow, so neither is computed (DISABLE_BLACK_SKIP, benchmarks only, computes them anyway)
    if (steps >= uMaxSteps) return vec3(0.0);
#endif
    vec3 normal = calculateNormal(p, t, viewDir, centreDE);
    float light[3];
    for (int k = 0; k < 3; k++) {
        light[k] = max(dot(normal, normalize(uLightPosition[k] - vec3(p))), 0.0);
    }
    float shadow = 1.0;
#ifdef SHADOWS
    // a surface facing away from light 0 is dark anyway: no shadow ray for it
    // (DISABLE_SHADOW_SKIP, benchmarks only, marches it all the same)
#ifdef DISABLE_SHADOW_SKIP
    shadow = shadowCalc(p, normal, uAlpha * t, hint);
#else
    if (light[0] > 0.0) shadow = shadowCalc(p, normal, uAlpha * t, hint);
#endif
#endif
    float occlusion = ambientOcclusion(p, normal, t, steps);       // Eq. 5.1 with AO_STEPS
    return occlusion * (uLightColor[0] * light[0] * shadow          // Eq. 5.2
                        + uLightColor[1] * light[1] + uLightColor[2] * light[2]);
}
