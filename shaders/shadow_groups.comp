#version 430
// Shadow groups (docs/rendering/shadows.md, "Shared shadow rays"), after pass 2: one invocation per
// SHADOW_GROUP x SHADOW_GROUP group of pixels. Its leader, the centre pixel if it faces light 0, else
// the first that does, marches its own shadow ray, the same as pass 3 would, and records on the way
// (MARCH_COVER, march_cover.glsl) the parts of the ray its DE balls prove clear for every ray within
// delta(t) = offset + turn t of it: a ray whose origin lies within `offset` of the leader's and whose
// direction lies within `turn` of the leader's. The other hit pixels of the group near the leader's
// are its followers. Their normals, and so their rays' origins, are pass 3's, so `offset` is a bound:
//     |o_i - o_L| <= |p_i - p_L| + 2 alpha |t_i - t_L| + 2 alpha t_L |n_i - n_L|
// (o = p + 2 alpha t n, shadow_ray.glsl) with |n_i - n_L| <= NORMAL_SPREAD; pass 3 (shade.glsl
// shadowCalc) checks each follower's ray against the leader's and skips the parts only where it is
// that near. It takes the leader's shadow as it is; where the leader was blocked a follower first
// evaluates its own ray once at the leader's blocking distance.

#include "camera.glsl"
#include "fractal.glsl"
#include "march.glsl"
#include "soft_shadow.glsl"
#include "ao.glsl"
#include "shadow_march.glsl"
#include "shadow_ray.glsl"
#include "normal.glsl"
#include "shadow_group_data.glsl"
#include "de_counter.glsl"

layout(local_size_x = WORK_GROUP_X, local_size_y = WORK_GROUP_Y) in;
uniform sampler2D uMarch;    // pass 2 output: (t, steps, hit, DE at t)
uniform ivec2 uTileOrigin;   // first group of the dispatch
uniform ivec2 uTileEnd;      // one past its last

// A pixel follows its group's leader only where its hit point lies within this many of the leader's
// pixel footprints (further off, on another surface, the leader's balls shrunk by that offset would
// prove little for the others)
#define FOLLOWER_REACH 16.0
// The normals' spread the offset allows for: a follower whose normal is further from the leader's
// marches on its own (pass 3 checks)
#define NORMAL_SPREAD 0.25
// Float directions put a ray's point up to a few ulps of its distance off the exact line.
#define DIRECTION_EPSILON 1e-6

// The hit point of pixel i of a group (as shade_pixel.glsl has it, to the bit): false where its ray
// missed, its pixel is outside the image or (AO_ZERO_AT_MAX_STEPS) pass 3 paints it black.
bool groupHit(ivec2 group, int i, out ivec2 pixel, out real3 p, out vec4 m) {
    pixel = SHADOW_GROUP * group + ivec2(i % SHADOW_GROUP, i / SHADOW_GROUP);
    p = real3(0.0);
    m = vec4(0.0);
    if (any(greaterThanEqual(pixel, uImageSize))) return false;
    m = texelFetch(uMarch, texelOfPixel(pixel), 0);
    p = uEye + m.x * rayDirection(imagePlane(vec2(pixel) + 0.5));
#if defined(AO_ZERO_AT_MAX_STEPS) && !defined(DISABLE_BLACK_SKIP)
    if (int(m.y) >= uMaxSteps) return false;     // black in pass 3 (shade.glsl): no shadow ray
#endif
    return m.z > 0.5;
}

// Each pixel is read twice (to find the leader, then its followers) rather than kept in arrays: an
// array indexed by the leader's place goes to local memory.
void main() {
    ivec2 group = uTileOrigin + ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(group, uTileEnd))) return;
    ShadowGroup q;
    q.start = q.stop = PartVector(0.0);
    q.ratio = PartVector(1e30);
    q.light = 1.0;
    q.blockedAt = 0.0;
    q.leader = -1;
    q.followers = 0;
    q.origin = q.dir = vec4(0.0);
    // the leader: the centre first, then the others in order
    const int centre = GROUP_PIXELS / 2;   // the middle pixel of an odd group
    ivec2 pixel;
    real3 p, pL = real3(0.0);
    vec4 m;
    float tL = 0.0;
    vec3 normal = vec3(0.0);
    for (int k = 0; k < GROUP_PIXELS && q.leader < 0; k++) {
        int i = k == 0 ? centre : (k <= centre ? k - 1 : k);
        if (!groupHit(group, i, pixel, p, m)) continue;
        vec3 n = calculateNormal(p, m.x, rayDirection(imagePlane(vec2(pixel) + 0.5)), m.w);
#ifndef DISABLE_SHADOW_SKIP
        if (!(max(dot(n, normalize(uLightPosition[0] - vec3(p))), 0.0) > 0.0)) continue;   // as shade.glsl
#endif
        q.leader = i;
        pL = p;
        tL = m.x;
        normal = n;
    }
    ShadowRay ray;
    if (q.leader >= 0 && shadowRay(pL, normal, uAlpha * tL, ray)) {
        // the followers: the other hit pixels near the leader
        float offset = 0.0, turn = 0.0;
        for (int i = 0; i < GROUP_PIXELS; i++) {
            if (i == q.leader || !groupHit(group, i, pixel, p, m)) continue;
            float apart = float(length(p - pL));
            if (apart > FOLLOWER_REACH * tL * uPixelAngle) continue;
            offset = max(offset, apart + 2.0 * uAlpha * abs(m.x - tL));
            turn = max(turn, length(normalize(vec3(uLightPosition[0] - p)) - ray.dir));
            q.followers |= 1 << i;
        }
        offset += 2.0 * uAlpha * tL * NORMAL_SPREAD;
        turn = turn * 1.001 + 2.0 * DIRECTION_EPSILON;
        q.origin = vec4(vec3(ray.origin), offset);
        q.dir = vec4(ray.dir, turn);
        MarchHooks h = NO_HOOKS;
        // float rounding: of the offset (relative), of the points on the rays (ulps of their size)
        h.coverOffset = offset * 1.001 + 8.0 * float(REAL_EPSILON) * (float(length(ray.origin)) + ray.tEnd);
        h.coverTurn = turn * 1.001;
        float tStop;
        q.light = shadowLight(ray, MARCH_COVER, h, tStop);
        storeCoverPart(h);
        if (q.light == 0.0) q.blockedAt = max(tStop, 1e-30);
        if (q.followers != 0) {
            q.start = h.skipStart;
            q.stop = h.skipStop;
            q.ratio = h.skipRatio;
        }
    }
    shadowGroups[groupIndex(group)] = q;
    countDEEvaluations(groupIndex(group));
}
