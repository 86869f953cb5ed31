#version 430
// Shadow groups (docs/rendering/shadows.md, "Shared shadow rays"), after pass 2: one invocation per
// SHADOW_GROUP x SHADOW_GROUP group of pixels. Its leader, the centre pixel (the first pixel that hit
// where the centre's ray missed), marches its own shadow ray where it faces light 0, the same as
// pass 3 would, and records on the way
// (MARCH_COVER, march_cover.glsl) the parts of the ray its DE balls prove clear for every ray within
// delta(t) = offset + turn t of it: a ray whose origin lies within `offset` of the leader's and whose
// direction lies within `turn` of the leader's. The other pixels of the group are its followers where
// their rays are that near, which pass 3 (shade.glsl shadowCalc) checks, ray by ray, before it skips
// the parts: their normals, and so their rays' origins, are pass 3's. So this pass reads only the
// leader's pixel: one invocation per group has few threads to hide its reads with, and reading the
// followers too cost more than the leader's march (docs/what-we-tried.md). Pass 3 takes the leader's
// shadow as it is; where the leader was blocked a follower first evaluates its own ray once at the
// leader's blocking distance.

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

// The leader's balls are shrunk for rays whose origins lie within FOLLOWER_OFFSET pixel footprints
// of its own (at its distance t), which holds for most followers of a 3 x 3 group and keeps the
// shrink small (docs/rendering/shadows.md, "Shared shadow rays"); a follower further off marches on
// its own (pass 3 checks).
#define FOLLOWER_OFFSET 4.0
// Float directions put a ray's point up to a few ulps of its distance off the exact line.
#define DIRECTION_EPSILON 1e-6

// The leader of a group: its centre pixel, or where the centre's ray missed (or pass 3 paints it
// black) the first pixel that hit; -1 where none did. p, t, normal: its hit
// point, distance and shading normal, as pass 3 (shade_pixel.glsl, shade.glsl) computes them, to the bit.
int groupLeader(ivec2 group, out real3 p, out float t, out vec3 normal) {
    const int centre = GROUP_PIXELS / 2;   // the middle pixel of an odd group
    p = real3(0.0);
    t = 0.0;
    normal = vec3(0.0);
    for (int k = 0; k < GROUP_PIXELS; k++) {
        int i = k == 0 ? centre : (k <= centre ? k - 1 : k);
        ivec2 pixel = SHADOW_GROUP * group + ivec2(i % SHADOW_GROUP, i / SHADOW_GROUP);
        if (any(greaterThanEqual(pixel, uImageSize))) continue;
        vec4 m = texelFetch(uMarch, texelOfPixel(pixel), 0);
        if (!(m.z > 0.5) || paintedBlack(int(m.y))) continue;   // ao.glsl
        vec3 dir = rayDirection(imagePlane(vec2(pixel) + 0.5));
        p = uEye + m.x * dir;
        t = m.x;
        normal = calculateNormal(p, t, dir, m.w);
        return i;
    }
    return -1;
}

void main() {
    ivec2 group = uTileOrigin + ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(group, uTileEnd))) return;
    ShadowGroup q;
    q.start = q.stop = PartVector(0.0);
    q.ratio = PartVector(1e30);
    q.light = 1.0;
    q.blockedAt = 0.0;
    q.origin = q.dir = vec4(0.0);
    real3 p;
    float t;
    vec3 normal;
    q.leader = groupLeader(group, p, t, normal);
    ShadowRay ray;
    bool facing = q.leader >= 0;
#ifndef DISABLE_SHADOW_SKIP
    facing = facing && max(dot(normal, normalize(uLightPosition[0] - vec3(p))), 0.0) > 0.0;   // as shade.glsl
#endif
    if (!facing) q.leader = -1;    // no shadow ray: pass 3 marches the group's pixels on their own
    if (facing && shadowRay(p, normal, uAlpha * t, ray)) {
        // the followers' allowance: origins within `offset`, and so hit points about as near, whose
        // directions to the light then turn by at most about offset / (distance to the light - offset)
        float offset = FOLLOWER_OFFSET * t * uPixelAngle;
        float turn = offset / max(ray.lightDistance - offset, 1e-6) + 2.0 * DIRECTION_EPSILON;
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
        q.start = h.skipStart;
        q.stop = h.skipStop;
        q.ratio = h.skipRatio;
    }
    shadowGroups[groupIndex(group)] = q;
    countDEEvaluations(groupIndex(group));
}
