#version 430
// Shadow groups (docs/rendering/shadows.md, "Shared shadow rays"), after pass 2: one invocation per
// SHADOW_GROUP x SHADOW_GROUP group of pixels. It computes the shading normal of each of its pixels
// for pass 3. Its leader, the centre pixel if it faces light 0, else the first that does, marches its
// own shadow ray, the same as pass 3 would, and records on the way (MARCH_COVER, march_cover.glsl) the parts of the ray
// its DE balls prove clear for every ray within delta(t) = offset + turn t of it. The other hit pixels
// of the group that face the light and whose rays start near its own are its followers: their shadow rays' origins lie
// within offset of the leader's and their directions within turn. Pass 3 (shade.glsl shadowCalc)
// takes the leader's shadow as it is, and marches each follower's ray with the parts skipped; where the
// leader was blocked a follower first evaluates its own ray once at the leader's blocking distance.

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

// A pixel follows its group's leader only where its shadow ray starts within this many of the
// leader's pixel footprints of the leader's (further off, on another surface, the leader's balls
// shrunk by that offset would prove little for the others)
#define FOLLOWER_REACH 16.0
// Float directions put a ray's point up to a few ulps of its distance off the exact line.
#define DIRECTION_EPSILON 1e-6

void main() {
    ivec2 group = uTileOrigin + ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(group, uTileEnd))) return;
    ShadowGroup q;
    q.start = q.stop = vec4(0.0);
    q.ratio = vec4(1e30);
    q.light = 1.0;
    q.blockedAt = 0.0;
    q.leader = -1;
    q.followers = 0;
    // each pixel's hit point and, where pass 3 shades it, its normal and whether it faces light 0
    real3 p[GROUP_PIXELS];
    float t[GROUP_PIXELS];
    bool facing[GROUP_PIXELS];
    const int centre = GROUP_PIXELS / 2;   // the middle pixel of an odd group
    for (int i = 0; i < GROUP_PIXELS; i++) {
        ivec2 pixel = SHADOW_GROUP * group + ivec2(i % SHADOW_GROUP, i / SHADOW_GROUP);
        q.normal[i] = vec4(0.0);
        facing[i] = false;
        if (any(greaterThanEqual(pixel, uImageSize))) continue;
        vec4 m = texelFetch(uMarch, texelOfPixel(pixel), 0);
        vec3 dir = rayDirection(imagePlane(vec2(pixel) + 0.5));
        p[i] = uEye + m.x * dir;          // as shade_pixel.glsl has it, to the bit
        t[i] = m.x;
        if (!(m.z > 0.5)) continue;
#if defined(AO_ZERO_AT_MAX_STEPS) && !defined(DISABLE_BLACK_SKIP)
        if (int(m.y) >= uMaxSteps) continue;      // black in pass 3 (shade.glsl): no normal, no shadow ray
#endif
        vec3 n = calculateNormal(p[i], t[i], dir, m.w);
        q.normal[i] = vec4(n, 1.0);
#ifdef DISABLE_SHADOW_SKIP
        facing[i] = true;
#else
        facing[i] = max(dot(n, normalize(uLightPosition[0] - vec3(p[i]))), 0.0) > 0.0;   // as shade.glsl
#endif
        if (facing[i] && (q.leader < 0 || i == centre)) q.leader = i;
    }
    ShadowRay ray;
    int leader = q.leader;
    if (leader >= 0 && shadowRay(p[leader], q.normal[leader].xyz, uAlpha * t[leader], ray)) {
        // the followers: the other pixels facing the light whose rays start near the leader's
        float offset = 0.0, turn = 0.0;
        for (int i = 0; i < GROUP_PIXELS; i++) {
            if (i == leader || !facing[i]) continue;
            real3 origin = p[i] + q.normal[i].xyz * (2.0 * uAlpha * t[i]);   // as shadow_ray.glsl
            float off = float(length(origin - ray.origin));
            if (off > FOLLOWER_REACH * t[leader] * uPixelAngle) continue;
            offset = max(offset, off);
            turn = max(turn, length(normalize(vec3(uLightPosition[0] - p[i])) - ray.dir));
            q.followers |= 1 << i;
        }
        MarchHooks h = NO_HOOKS;
        // float rounding: of the offsets (relative), of the points on the rays (ulps of their size)
        h.coverOffset = offset * 1.001 + 8.0 * float(REAL_EPSILON) * (float(length(ray.origin)) + ray.tEnd);
        h.coverTurn = turn * 1.001 + 2.0 * DIRECTION_EPSILON;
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
