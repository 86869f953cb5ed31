// Light 0's shadow ray from a hit point, and the light it lets through (pass 3's shade.glsl, and the
// shadow groups' leaders: shadow_groups.comp). From the hit point p with shading normal n and hit
// threshold alpha t the ray starts at p + 2 alpha t n, out of the surface's epsilon shell, and goes
// toward the light along the direction from p; it ends where it reaches the light or leaves the ball
// of its hit region.
// Requires: march.glsl, soft_shadow.glsl (with SOFT_SHADOWS), shadow_march.glsl.

uniform vec3  uLightPosition[3];   // world positions; light 0 casts the shadow
uniform float uShadowAlpha;        // SHADOW_EPSILON_ALPHA
// a shadow ray's own step budget: SHADOW_STEP_FACTOR x the view ray's (2 in float, 4 in double builds, whose deep
// zooms' rays leave the surface slowly: docs/shadow-bundles.md, "Steps")
#ifndef SHADOW_STEP_FACTOR
#define SHADOW_STEP_FACTOR 1
#endif
#define SHADOW_MAX_STEPS (SHADOW_STEP_FACTOR * uMaxSteps)

struct ShadowRay { real3 origin; vec3 dir; float tEnd; float lightDistance; };

// The shadow ray of the hit point p; false where it misses its hit region's ball (it is lit).
bool shadowRay(real3 p, vec3 normal, float hitThreshold, out ShadowRay ray) {
    vec3 toLight = vec3(uLightPosition[0] - p);
    ray.lightDistance = length(toLight);
    ray.dir = toLight / ray.lightDistance;
    ray.origin = p + normal * (2.0 * hitThreshold);
    float tIn, tOut;
    if (!boundingInterval(vec3(ray.origin), ray.dir, uShadowAlpha, tIn, tOut)) return false;
    ray.tEnd = min(tOut, ray.lightDistance);
    return true;
}

// 1 where light 0 reaches the ray's end, 0 where the fractal is in the way (a hard shadow; with
// SOFT_SHADOWS a penumbra between): the march with the loop's `hooks` (h: their state, kept for the
// caller); tStop: where it stopped, the hit's parameter where it hit.
float shadowLight(ShadowRay ray, int hooks, inout MarchHooks h, out float tStop) {
#ifdef SOFT_SHADOWS
    return softShadow(ray.origin, ray.dir, ray.tEnd, uShadowAlpha, SHADOW_MAX_STEPS, hooks, h, tStop);   // soft_shadow.glsl
#else
    return marchShadow(ray.origin, ray.dir, ray.tEnd, uShadowAlpha, SHADOW_MAX_STEPS, hooks, h, tStop) ? 0.0 : 1.0;
#endif
}
