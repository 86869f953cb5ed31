// Shared shadow rays (SHADOW_GROUPS; docs/rendering/shadows.md, "Shared shadow rays"), pass 3 as a
// compute pass. A work group shades WORK_GROUP_X x WORK_GROUP_Y pixels, in warps of 8 x 4, and first
// splits them into GROUPS groups of SHADOW_GROUP x SHADOW_GROUP pixels. One lane per group marches the
// shadow ray of its leader, the centre pixel if it faces light 0, else the first that does, the same
// as its own pixel's pass 3 would, and records on the way (MARCH_COVER, march_cover.glsl) the parts of
// the ray its DE balls prove clear for every ray within delta(t) = offset + turn t of it: a ray whose
// origin lies within `offset` of the leader's and whose direction lies within `turn` of the leader's.
// The other hit pixels of the group near the leader's are its followers. Their normals, and so their
// rays' origins, are their own lanes', so `offset` is a bound:
//     |o_i - o_L| <= |p_i - p_L| + 2 alpha |t_i - t_L| + 2 alpha t_L |n_i - n_L|
// (o = p + 2 alpha t n, shadow_ray.glsl) with |n_i - n_L| <= NORMAL_SPREAD; shade.glsl's shadowCalc
// checks each follower's ray against the leader's and skips the parts only where it is that near. The
// leader's pixel takes its shadow as it is; where the leader was blocked a follower first evaluates its
// own ray once at the leader's blocking distance.
// One dispatch holds both halves, so that an SM runs other work groups' shading while a work group's
// leaders march (a pass of its own for the leaders, a ninth of the rays with long chains each, left
// the SMs waiting on the chains).
// It takes the place of compute_pixel.glsl (the same tile uniforms, another layout).
// Requires: camera.glsl, march.glsl, shadow_ray.glsl, normal.glsl, uMarch (pass 2's output),
// SHADOW_GROUP, WORK_GROUP_X and WORK_GROUP_Y (multiples of 8 and 4 and of SHADOW_GROUP) and
// WORK_GROUP_INVOCATIONS, their product (app/gpu/pass_programs.py).

#include "shadow_hint.glsl"

#define GROUP_PIXELS (SHADOW_GROUP * SHADOW_GROUP)
#define GROUPS_X (WORK_GROUP_X / SHADOW_GROUP)
#define GROUPS (GROUPS_X * (WORK_GROUP_Y / SHADOW_GROUP))

layout(local_size_x = WORK_GROUP_INVOCATIONS) in;   // WORK_GROUP_X x WORK_GROUP_Y (GLSL 4.30 takes no expression here)

uniform ivec2 uTileOrigin;   // first pixel of the tile
uniform ivec2 uTileEnd;      // one past its last pixel

// A pixel follows its group's leader only where its hit point lies within this many of the leader's
// pixel footprints (further off, on another surface, the leader's balls shrunk by that offset would
// prove little for the others)
#define FOLLOWER_REACH 16.0
// The normals' spread the offset allows for: a follower whose normal is further from the leader's
// marches on its own (shadowCalc checks)
#define NORMAL_SPREAD 0.25
// Float directions put a ray's point up to a few ulps of its distance off the exact line.
#define DIRECTION_EPSILON 1e-6

struct ShadowGroup {
    vec4 start, stop, ratio;   // parts [start, stop) of a follower's ray known clear, in its own
                               // parameter, and the smallest DE / t a follower can have in each
    vec4 origin;               // the leader's ray: the parts hold for a ray whose origin is within
    vec4 dir;                  // origin.w of origin.xyz and direction within dir.w of dir.xyz
    float light;               // the leader's shadow
    float blockedAt;           // where the leader's ray hit (0: it did not)
    int leader;                // the leader's place in the group, x + SHADOW_GROUP y (-1: none)
    int followers;             // bit i: pixel i of the group may be a follower
};
shared ShadowGroup sGroups[GROUPS];

ivec2 workGroupOrigin() { return uTileOrigin + ivec2(gl_WorkGroupID.xy) * ivec2(WORK_GROUP_X, WORK_GROUP_Y); }

// This invocation's pixel: warp w (32 invocations) shades the w-th 8 x 4 tile of the work group's
// pixels, row by row; false outside the tile.
bool groupPixel(out ivec2 pixel) {
    int i = int(gl_LocalInvocationIndex), w = i / 32, lane = i % 32;
    const int warpsX = WORK_GROUP_X / 8;
    pixel = workGroupOrigin() + ivec2(8 * (w % warpsX) + lane % 8, 4 * (w / warpsX) + lane / 8);
    return all(lessThan(pixel, uTileEnd));
}

// The pixel at place i of group g of this work group.
ivec2 groupMember(int g, int i) {
    return workGroupOrigin() + SHADOW_GROUP * ivec2(g % GROUPS_X, g / GROUPS_X)
         + ivec2(i % SHADOW_GROUP, i / SHADOW_GROUP);
}

ShadowGroup leadGroup(int g) {
    ShadowGroup q;
    q.start = q.stop = vec4(0.0);
    q.ratio = vec4(1e30);
    q.origin = q.dir = vec4(0.0);
    q.light = 1.0;
    q.blockedAt = 0.0;
    q.leader = -1;
    q.followers = 0;
    // each pixel's hit point, as shade_pixel.glsl has it, to the bit
    real3 p[GROUP_PIXELS];
    float t[GROUP_PIXELS];
    bool hit[GROUP_PIXELS];
    vec4 m[GROUP_PIXELS];
    for (int i = 0; i < GROUP_PIXELS; i++) {
        ivec2 pixel = groupMember(g, i);
        hit[i] = false;
        if (any(greaterThanEqual(pixel, uTileEnd))) continue;
        m[i] = texelFetch(uMarch, texelOfPixel(pixel), 0);
        p[i] = uEye + m[i].x * rayDirection(imagePlane(vec2(pixel) + 0.5));
        t[i] = m[i].x;
        hit[i] = m[i].z > 0.5;
#if defined(AO_ZERO_AT_MAX_STEPS) && !defined(DISABLE_BLACK_SKIP)
        hit[i] = hit[i] && int(m[i].y) < uMaxSteps;   // black in pass 3 (shade.glsl): no shadow ray
#endif
    }
    // the leader: the centre first, then the others in order
    vec3 normal = vec3(0.0);
    const int centre = GROUP_PIXELS / 2;
    for (int k = 0; k < GROUP_PIXELS && q.leader < 0; k++) {
        int i = k == 0 ? centre : (k <= centre ? k - 1 : k);
        if (!hit[i]) continue;
        vec3 n = calculateNormal(p[i], t[i], rayDirection(imagePlane(vec2(groupMember(g, i)) + 0.5)), m[i].w);
#ifndef DISABLE_SHADOW_SKIP
        if (!(max(dot(n, normalize(uLightPosition[0] - vec3(p[i]))), 0.0) > 0.0)) continue;   // as shade.glsl
#endif
        q.leader = i;
        normal = n;
    }
    ShadowRay ray;
    int leader = q.leader;
    if (leader < 0 || !shadowRay(p[leader], normal, uAlpha * t[leader], ray)) return q;
    float offset = 0.0, turn = 0.0;
    for (int i = 0; i < GROUP_PIXELS; i++) {
        if (i == leader || !hit[i]) continue;
        float apart = float(length(p[i] - p[leader]));
        if (apart > FOLLOWER_REACH * t[leader] * uPixelAngle) continue;
        offset = max(offset, apart + 2.0 * uAlpha * abs(t[i] - t[leader]));
        turn = max(turn, length(normalize(vec3(uLightPosition[0] - p[i])) - ray.dir));
        q.followers |= 1 << i;
    }
    offset += 2.0 * uAlpha * t[leader] * NORMAL_SPREAD;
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
    return q;
}

// The first GROUPS invocations (one warp) march the work group's leaders; every invocation waits for them.
void leadGroups() {
    int i = int(gl_LocalInvocationIndex);
    if (i < GROUPS) sGroups[i] = leadGroup(i);
    memoryBarrierShared();
    barrier();
}

// What pass 3 knows of a pixel's shadow ray from its group (shadow_hint.glsl): the leader's shadow
// itself, or a follower's parts (for rays near the leader's) and witness, or nothing.
ShadowHint shadowHintOfGroup(ivec2 pixel) {
    ivec2 inside = pixel - workGroupOrigin();
    int g = (inside.x / SHADOW_GROUP) + GROUPS_X * (inside.y / SHADOW_GROUP);
    int place = (inside.x % SHADOW_GROUP) + SHADOW_GROUP * (inside.y % SHADOW_GROUP);
    ShadowHint hint = NO_SHADOW_HINT;
    if (place == sGroups[g].leader) {
        hint.known = sGroups[g].light;
    } else if ((sGroups[g].followers & (1 << place)) != 0) {
        hint.start = sGroups[g].start;
        hint.stop = sGroups[g].stop;
        hint.ratio = sGroups[g].ratio;
        hint.witness = sGroups[g].blockedAt;
        hint.near = sGroups[g].origin;
        hint.nearDir = sGroups[g].dir;
    }
    return hint;
}
