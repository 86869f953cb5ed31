#version 430
// Shadow bundles (docs/shadow-bundles.md), after pass 2. The shadow rays of a tile of pixels run
// toward light 0 from points within a small ball (centre c, radius R), so at a fraction u of their
// way every one lies within rho(u) = (1 - u) R + (offset of its origin) of the axis point
// x(u) = c + u (L - c). The axis is marched once, with steps shortened by rho and the hit margin,
// so that each step's DE ball holds that step of every ray of the tile and no point of it passes
// their hit test. Pass 3 (shade.glsl) marches each shadow ray only outside the bundles' parts.
// One work group per coarse tile of SHADOW_BUNDLE_COARSE^2 fine tiles, one invocation per fine
// tile of SHADOW_BUNDLE_SIZE^2 pixels: the coarse bundle (its R from the fine tiles' balls) is
// marched first, then each fine bundle up to where the coarse one takes over.

#include "camera.glsl"
#include "fractal.glsl"
#include "march.glsl"
#include "shadow_bundle_data.glsl"
#include "de_counter.glsl"

uniform sampler2D uMarch;          // pass 2 output: (t, steps, hit, DE at t)
uniform vec3  uLightPosition[3];   // light 0 casts the shadow
uniform float uShadowAlpha;

layout(local_size_x = SHADOW_BUNDLE_COARSE, local_size_y = SHADOW_BUNDLE_COARSE) in;
uniform ivec2 uTileOrigin;   // first coarse tile of the dispatch
uniform ivec2 uTileEnd;      // one past its last

// A bundle may take this many times a ray's step budget: its cost is shared by a whole tile. The
// coarse bundle reaches far from a deep zoom's surface (~log(1 / depth) / log(1 + sin) steps).
#define FINE_STEP_FACTOR 4
#define COARSE_STEP_FACTOR 20
// Float directions put a ray's point up to a few ulps of its distance off the exact line.
#define DIRECTION_EPSILON 1e-6

// The bundle of the rays from the hit points within R (float) of c toward `light`, whose origins lie
// up to `offset` off their hit points (shade.glsl starts a shadow ray 2 alpha t off the surface);
// it ends at the fraction `handOver` of the way (where the coarse bundle takes over) or after
// maxSteps DE evaluations.
ShadowBundle marchBundle(real3 c, float R, float offset, vec3 light, float handOver, int maxSteps) {
    ShadowBundle b = NO_BUNDLE;
    vec3 toLight = vec3(real3(light) - c);
    float D = length(toLight);
    vec3 axis = toLight / D;
    // a ray's distance from its hit point at axis distance s is at most s k (|L - P| <= D + R)
    float k = 1.0 + R / D;
    float tIn, tOut;
    // every ray is inside its hit region's ball at the start and leaves it for good: once the axis
    // point is this far out, all of them are past it
    float outer = hitRegionRadius(vec3(c), uShadowAlpha) * (1.0 + uShadowAlpha) + 2.0 * R + offset;
    if (!ballInterval(vec3(c), axis, outer, tIn, tOut)) tOut = 0.0;
    float sEnd = min(tOut, D);
    float s = 2.0 * (R + offset);   // the axis starts clear of the tile's own points
    bool bundled = false;
    float reach = 0.0;   // the largest DE any ray can see so far (non-decreasing)
    sEnd = min(sEnd, handOver * D);
    for (int steps = 0; steps < maxSteps && s < sEnd; steps++) {
        float d = float(DE(c + real(s) * real3(axis)));
        float rho = R * (1.0 - s / D) + offset + DIRECTION_EPSILON * s
                    + 4.0 * float(REAL_EPSILON) * (float(length(c)) + s);
        // largest h with rho + h + (hit margin at s + h) <= d
        float h = (d - rho - uShadowAlpha * k * s) / (1.0 + uShadowAlpha * k);
        if (h >= 0.25 * d) {         // at least a quarter of a ray's own step: a bundle step
            // a ray's own step from a point of this part is at most d + rho + h long, and its part
            // is at least h (1 - R / D) long
            reach = max(reach, d + rho + h);
            if (!bundled) {
                b.start = s / D;
                b.reach = reach;
                bundled = true;
            }
            b.ratio = min(b.ratio, d / s);
            b.steps += h * (1.0 - R / D) / reach;
            s += h;
            b.stop = s >= sEnd && handOver >= 1.0 ? 1.0 : s / D;
        } else if (bundled || d < uShadowAlpha * s) {
            break;                   // a surface near the bundle: each ray goes on alone from b.stop
        } else {
            s += d;                  // the axis alone, until its DE ball is large enough
        }
    }
    return b;
}

// The hit point of a pixel, false where its ray missed or the pixel is outside the image.
bool hitPoint(ivec2 pixel, out real3 p, out float t) {
    if (any(greaterThanEqual(pixel, uImageSize))) return false;
    vec4 m = texelFetch(uMarch, texelOfPixel(pixel), 0);
    t = m.x;
    p = uEye + rayReal(m.x) * rayDirection(imagePlane(vec2(pixel) + 0.5));
    return m.z > 0.5;
}

shared real3 sCentre[SHADOW_BUNDLE_COARSE * SHADOW_BUNDLE_COARSE];
shared float sRadius[SHADOW_BUNDLE_COARSE * SHADOW_BUNDLE_COARSE];
shared float sTMax[SHADOW_BUNDLE_COARSE * SHADOW_BUNDLE_COARSE];
shared int sCount[SHADOW_BUNDLE_COARSE * SHADOW_BUNDLE_COARSE];
shared float sHandOver;

void main() {
    ivec2 coarse = uTileOrigin + ivec2(gl_WorkGroupID.xy);
    ivec2 tile = coarse * SHADOW_BUNDLE_COARSE + ivec2(gl_LocalInvocationID.xy);
    uint me = gl_LocalInvocationIndex;
    // this fine tile's hit points: their centre c, their largest distance R from it, the largest t
    ivec2 first = tile * SHADOW_BUNDLE_SIZE;
    real3 sum = real3(0.0), p, c = real3(0.0);
    float t, tMax = 0.0, R = 0.0;
    int n = 0;
    for (int i = 0; i < SHADOW_BUNDLE_SIZE * SHADOW_BUNDLE_SIZE; i++) {
        if (!hitPoint(first + ivec2(i % SHADOW_BUNDLE_SIZE, i / SHADOW_BUNDLE_SIZE), p, t)) continue;
        sum += p;
        tMax = max(tMax, t);
        n++;
    }
    if (n > 0) {
        c = sum / real(n);
        for (int i = 0; i < SHADOW_BUNDLE_SIZE * SHADOW_BUNDLE_SIZE; i++) {
            if (hitPoint(first + ivec2(i % SHADOW_BUNDLE_SIZE, i / SHADOW_BUNDLE_SIZE), p, t))
                R = max(R, float(length(p - c)));
        }
        R *= 1.0001;   // float rounding of the lengths
    }
    sCentre[me] = c;
    sRadius[me] = R;
    sTMax[me] = tMax;
    sCount[me] = n;
    memoryBarrierShared();   // the writes above seen by the whole work group once past the barrier
    barrier();
    bool inside = all(lessThan(coarse, uTileEnd));
    if (me == 0u) {
        // the coarse tile's ball holds every fine tile's ball
        real3 cc = real3(0.0);
        int nn = 0;
        float tt = 0.0, rr = 0.0;
        for (int k = 0; k < SHADOW_BUNDLE_COARSE * SHADOW_BUNDLE_COARSE; k++) {
            cc += real(sCount[k]) * sCentre[k];
            nn += sCount[k];
            tt = max(tt, sTMax[k]);
        }
        ShadowBundle b = NO_BUNDLE;
        if (nn > 0) {
            cc /= real(nn);
            for (int k = 0; k < SHADOW_BUNDLE_COARSE * SHADOW_BUNDLE_COARSE; k++) {
                if (sCount[k] > 0) rr = max(rr, float(length(sCentre[k] - cc)) + sRadius[k]);
            }
            b = marchBundle(cc, rr * 1.0001, 2.0 * uAlpha * tt * 1.0001, uLightPosition[0], 1.0,
                            COARSE_STEP_FACTOR * uMaxSteps);
        }
        sHandOver = b.stop > b.start ? b.start : 1.0;
        if (inside) shadowBundles[uBundleTiles.y + coarse.y * uCoarseBundlesPerRow + coarse.x] = b;
    }
    memoryBarrierShared();
    barrier();
    ShadowBundle b = NO_BUNDLE;
    if (n > 0) b = marchBundle(c, R, 2.0 * uAlpha * tMax * 1.0001, uLightPosition[0], sHandOver,
                               FINE_STEP_FACTOR * uMaxSteps);
    bool tileInside = inside && all(lessThan(first, uImageSize));
    if (tileInside) shadowBundles[tile.y * uBundleTiles.x + tile.x] = b;
    if (tileInside) countDEEvaluations(tile.y * uBundleTiles.x + tile.x);   // the coarse march counts in tile 0's slot
}
