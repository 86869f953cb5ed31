#version 430
// Shadow bundles (docs/shadow-bundles.md), after pass 2. The shadow rays of a tile of pixels run
// toward light 0 from points within a small ball (centre c, radius R), so at a fraction u of their
// way every one lies within rho(u) = (1 - u) R + (offset of its origin) of the axis point
// x(u) = c + u (L - c). The axis is marched once, with steps shortened by rho and the hit margin,
// so that each step's DE ball holds that step of every ray of the tile and no point of it passes
// their hit test. Pass 3 (shade.glsl) marches each shadow ray only outside the bundles' parts.
// One work group per coarse tile of SHADOW_BUNDLE_COARSE^2 fine tiles, one invocation per fine
// tile of SHADOW_BUNDLE_SIZE^2 pixels: the coarse bundle (its R from the fine tiles' balls) is
// marched first, by all invocations together, then each fine bundle by its own invocation up to
// where the coarse one takes over.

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

// The geometry shared by a bundle's marches: the rays from the hit points within R (float) of c
// toward `light`, their origins up to `offset` off their hit points (shade.glsl starts a shadow ray
// 2 alpha t off the surface).
struct BundleAxis {
    real3 c; vec3 axis; float R, offset, D, k;
    float sBegin;   // where the axis starts: clear of the tile's own points
    float sEnd;     // where it ends: the hand-over, the light, or out of the ball where rays can stop
};

BundleAxis bundleAxis(real3 c, float R, float offset, vec3 light, float handOver) {
    BundleAxis a;
    vec3 toLight = vec3(real3(light) - c);
    a.c = c; a.R = R; a.offset = offset;
    a.D = length(toLight);
    a.axis = toLight / a.D;
    // a ray's distance from its hit point at axis distance s is at most s k (|L - P| <= D + R)
    a.k = 1.0 + R / a.D;
    // every ray is inside its hit region's ball at the start and leaves it for good: once the axis
    // point is this far out, all of them are past it
    float tIn, tOut;
    float outer = hitRegionRadius(vec3(c), uShadowAlpha) * (1.0 + uShadowAlpha) + 2.0 * R + offset;
    if (!ballInterval(vec3(c), a.axis, outer, tIn, tOut)) tOut = 0.0;
    a.sEnd = min(min(tOut, a.D), handOver * a.D);
    a.sBegin = 2.0 * (R + offset);
    return a;
}

// The largest h with rho + h + (hit margin at s + h) <= d at axis distance s, where DE(x(s)) = d:
// the part [s, s + h] of every ray of the bundle passes no hit test (docs/shadow-bundles.md). rho:
// how far a ray lies from the axis point there.
float bundleStep(BundleAxis a, float s, float d) {
    float rho = a.R * (1.0 - s / a.D) + a.offset + DIRECTION_EPSILON * s
          + 4.0 * float(REAL_EPSILON) * (float(length(a.c)) + s);
    return (d - rho - uShadowAlpha * a.k * s) / (1.0 + uShadowAlpha * a.k);
}

// A part is a bundle step when it is at least a quarter of a ray's own step there.
bool isBundleStep(float h, float d) { return h >= 0.25 * d; }

// The fine bundle of one tile, marched by one invocation: it ends at the fraction `handOver` of the
// way (where the coarse bundle takes over) or after maxSteps DE evaluations.
ShadowBundle marchBundle(real3 c, float R, float offset, vec3 light, float handOver, int maxSteps) {
    ShadowBundle b = NO_BUNDLE;
    BundleAxis a = bundleAxis(c, R, offset, light, handOver);
    float s = a.sBegin;
    bool bundled = false;
    for (int steps = 0; steps < maxSteps && s < a.sEnd; steps++) {
        float d = float(DE(c + real(s) * real3(a.axis)));
        float h = bundleStep(a, s, d);
        if (isBundleStep(h, d)) {
            if (!bundled) {
                b.start = s / a.D;
                bundled = true;
            }
            b.ratio = min(b.ratio, d / s);
            s += h;
            b.stop = s >= a.sEnd && handOver >= 1.0 ? 1.0 : s / a.D;
        } else if (bundled || isHit(d, uShadowAlpha, s)) {
            break;                   // a surface near the bundle: each ray goes on alone from b.stop
        } else {
            s += d;                  // the axis alone, until its DE ball is large enough
        }
    }
    return b;
}

// The coarse bundle, marched by the whole work group together. Each round every invocation
// evaluates the DE at one axis point, the points spaced by the growth of the last parts, and
// invocation 0 chains their parts in order. A part [s, s + h] is valid wherever its point s lies, so
// the bundle covers the parts that overlap from its start on; a gap (a point beyond the covered end)
// starts the next round at that end with closer points. Before the bundle begins,
// the first point whose part is a bundle step starts it, and a point where the axis meets a surface
// (DE < shadowAlpha s) ends the march with no bundle, as the one-invocation march does.
#define COOPERATIVE_LANES (SHADOW_BUNDLE_COARSE * SHADOW_BUNDLE_COARSE)
shared float sSampleS[COOPERATIVE_LANES];
shared float sSampleD[COOPERATIVE_LANES];
shared float sBase, sGrowth, sCovered;
shared bool sBundled, sDone;
shared ShadowBundle sBundle;

ShadowBundle marchCoarseBundle(real3 c, float R, float offset, vec3 light, int maxEvaluations) {
    uint me = gl_LocalInvocationIndex;
    BundleAxis a = bundleAxis(c, R, offset, light, 1.0);
    if (me == 0u) {
        sBase = a.sBegin;
        sGrowth = uShadowAlpha;
        sCovered = 0.0;
        sBundled = false;
        sDone = !(a.sBegin < a.sEnd);
        sBundle = NO_BUNDLE;
    }
    memoryBarrierShared();
    barrier();
    for (int round = 0; round * COOPERATIVE_LANES < maxEvaluations; round++) {
        if (sDone) break;            // the same value in every invocation: written before the barrier
        float s = sBase * pow(1.0 + sGrowth, float(me));
        sSampleS[me] = s;
        sSampleD[me] = s < a.sEnd ? float(DE(c + real(s) * real3(a.axis))) : 0.0;
        memoryBarrierShared();
        barrier();
        if (me == 0u) {
            ShadowBundle b = sBundle;
            float covered = sCovered, growth = sGrowth;
            bool bundled = sBundled, done = false;
            float next = -1.0;       // where the next round starts
            for (int j = 0; j < COOPERATIVE_LANES && !done && next < 0.0; j++) {
                float sj = sSampleS[j], d = sSampleD[j];
                if (sj >= a.sEnd) {
                    if (bundled) next = covered; else done = true;   // reaching the end needs a bundle
                    break;
                }
                float h = bundleStep(a, sj, d);
                bool step = isBundleStep(h, d);
                if (!bundled) {
                    if (!step) {
                        if (isHit(d, uShadowAlpha, sj)) done = true;   // the axis meets a surface
                        else growth = d / sj;                          // the axis' own DE ball
                        continue;
                    }
                    bundled = true;
                    covered = sj;
                    b.start = sj / a.D;
                } else if (sj > covered) {
                    next = covered;                                    // a gap: closer points from its start
                    growth *= 0.5;
                    break;
                } else if (!step) {
                    done = true;                                       // a surface near the bundle
                    break;
                }
                covered = max(covered, sj + h);
                b.ratio = min(b.ratio, d / sj);
                growth = 0.95 * h / sj;                                // the next parts about as long
                if (covered >= a.sEnd) done = true;
            }
            if (bundled) b.stop = covered >= a.sEnd ? 1.0 : covered / a.D;
            if (next < 0.0) next = bundled ? covered : sSampleS[COOPERATIVE_LANES - 1] * (1.0 + growth);
            sBundle = b;
            sCovered = covered;
            sBundled = bundled;
            sBase = next;
            sGrowth = max(growth, 1e-4);
            sDone = done;
        }
        memoryBarrierShared();
        barrier();
    }
    return sBundle;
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
#ifdef COUNT_DE_EVALUATIONS
shared uint sOutsideEvaluations, sOutsideIterations;
#endif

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
    // the coarse tile's ball holds every fine tile's ball (every invocation computes it: the march
    // below takes the whole work group)
    real3 cc = real3(0.0);
    int nn = 0;
    float tt = 0.0, rr = 0.0;
    for (int k = 0; k < SHADOW_BUNDLE_COARSE * SHADOW_BUNDLE_COARSE; k++) {
        cc += real(sCount[k]) * sCentre[k];
        nn += sCount[k];
        tt = max(tt, sTMax[k]);
    }
    ShadowBundle coarseBundle = NO_BUNDLE;
    if (nn > 0) {                    // the same in every invocation of the work group
        cc /= real(nn);
        for (int k = 0; k < SHADOW_BUNDLE_COARSE * SHADOW_BUNDLE_COARSE; k++) {
            if (sCount[k] > 0) rr = max(rr, float(length(sCentre[k] - cc)) + sRadius[k]);
        }
        coarseBundle = marchCoarseBundle(cc, rr * 1.0001, 2.0 * uAlpha * tt * 1.0001, uLightPosition[0],
                                         COARSE_STEP_FACTOR * uMaxSteps);
    }
    float handOver = coarseBundle.stop > coarseBundle.start ? coarseBundle.start : 1.0;
    if (me == 0u && inside) shadowBundles[uBundleTiles.y + coarse.y * uCoarseBundlesPerRow + coarse.x] = coarseBundle;
    ShadowBundle b = NO_BUNDLE;
    if (n > 0) b = marchBundle(c, R, 2.0 * uAlpha * tMax * 1.0001, uLightPosition[0], handOver,
                               FINE_STEP_FACTOR * uMaxSteps);
    bool tileInside = inside && all(lessThan(first, uImageSize));
    if (tileInside) shadowBundles[tile.y * uBundleTiles.x + tile.x] = b;
#ifdef COUNT_DE_EVALUATIONS
    // an invocation whose tile lies outside the image has no slot: its coarse samples count in
    // invocation 0's (whose tile is inside wherever any is)
    if (me == 0u) sOutsideEvaluations = sOutsideIterations = 0u;
    memoryBarrierShared();
    barrier();
    if (!tileInside) {
        atomicAdd(sOutsideEvaluations, gDEEvaluations);
        atomicAdd(sOutsideIterations, gDEIterations);
    }
    memoryBarrierShared();
    barrier();
    if (me == 0u) {
        gDEEvaluations += sOutsideEvaluations;
        gDEIterations += sOutsideIterations;
    }
#endif
    if (tileInside) countDEEvaluations(tile.y * uBundleTiles.x + tile.x);   // coarse and fine evaluations alike
}
