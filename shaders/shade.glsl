// Shading (sections 5.2, 5.3): 4-tap gradient normal, three point lights of which light 0
// casts a hard shadow (SHADOWS), an ambient-occlusion factor (Eq. 5.2; ao.glsl picks the term).
// Requires: march.glsl, soft_shadow.glsl, ambientOcclusion (ao.glsl included before this file: its
// paintedBlack gives the black-pixel skip below). Hit points are real (precision.glsl);
// colours are float.

#include "shadow_hint.glsl"
#include "shadow_march.glsl"
#include "shadow_ray.glsl"
#include "normal.glsl"

uniform vec3  uLightColor[3];

#if defined(SHADOW_BUNDLES) || defined(SHADOW_GROUPS)
const int SHADOW_HOOKS = MARCH_SKIPS;   // the shadow rays jump over the parts their hint knows clear
#else
const int SHADOW_HOOKS = MARCH_PLAIN;
#endif

// 1 where light 0 reaches p, 0 where the fractal is in the way (a hard shadow; with SOFT_SHADOWS
// a penumbra between). The march skips what the hint knows to be clear (shadow_hint.glsl).
float shadowCalc(real3 p, vec3 normal, float hitThreshold, ShadowHint hint) {
    if (hint.known >= 0.0) return hint.known;
    ShadowRay ray;
    if (!shadowRay(p, normal, hitThreshold, ray)) return 1.0;
    if (hint.witness > 0.0) {
        // a point on the ray that passes the hit test blocks it: one evaluation, no march
        real d = DE(ray.origin + real(hint.witness) * real3(ray.dir));
        if (isHit(d, uShadowAlpha, rayReal(hint.witness))) return 0.0;
    }
    MarchHooks h = NO_HOOKS;
    bool near = hint.near.w < 0.0 || (distance(vec3(ray.origin), hint.near.xyz) <= hint.near.w
                                      && distance(ray.dir, hint.nearDir.xyz) <= hint.nearDir.w);
    if (near) {
        // the bundles' parts in this ray's own parameter (the ray from origin along dir is the
        // bundles' line from p to the light, moved by origin - p), past tEnd where clear to the end;
        // a group's are in it already
        float scale = hint.alongTheWay ? ray.lightDistance : 1.0;
        h.skipStart = hint.start * scale;
        h.skipStop = hint.stop * scale;
        if (hint.alongTheWay) h.skipStop = mix(h.skipStop, PartVector(ray.tEnd + 1.0), greaterThanEqual(hint.stop, PartVector(1.0)));
        h.skipRatio = hint.ratio;
    }
    float tStop;
    return shadowLight(ray, SHADOW_HOOKS, h, tStop);   // shadow_ray.glsl
}

vec3 background(vec3 dir) {
    return mix(vec3(0.02, 0.02, 0.03), vec3(0.10, 0.13, 0.20), 0.5 + 0.5 * dir.y);
}

// p = the hit point at ray parameter t, centreDE = DE(p) from pass 2, hint as in shadowCalc.
vec3 shadeHit(real3 p, vec3 viewDir, float t, int steps, float centreDE, ShadowHint hint) {
    if (paintedBlack(steps)) return vec3(0.0);   // ao.glsl: neither normal nor shadow is computed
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
