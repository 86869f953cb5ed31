// Shadow groups (shadow_groups.comp writes, pass 3 reads; docs/rendering/shadows.md, "Shared shadow
// rays"): per SHADOW_GROUP x SHADOW_GROUP group of pixels, what its leader's shadow ray found for the
// others, its followers. A group is SHADOW_GROUP_BYTES bytes, the
// stride app/gpu/renderer.py allocates.
// Requires: march.glsl (MARCH_PARTS), SHADOW_GROUP.

#include "shadow_hint.glsl"

#define GROUP_PIXELS (SHADOW_GROUP * SHADOW_GROUP)

struct ShadowGroup {
    vec4 origin;               // the leader's ray: its origin, and the parts hold for a ray whose
    vec4 dir;                  // origin is within origin.w of it and direction within dir.w of dir.xyz
    PartVector start, stop, ratio;   // parts [start, stop) of a follower's ray known clear, in its
                                     // own parameter, and the smallest DE / t a follower can have in each
    float light;               // the leader's shadow
    float blockedAt;           // where the leader's ray hit (0: it did not)
    int leader;                // the leader's place in the group, x + SHADOW_GROUP y (-1: none)
};
layout(std430, binding = 2) buffer ShadowGroups { ShadowGroup shadowGroups[]; };
uniform int uGroupsPerRow;

int groupIndex(ivec2 group) { return group.y * uGroupsPerRow + group.x; }
int placeInGroup(ivec2 pixel) { ivec2 q = pixel % SHADOW_GROUP; return q.x + SHADOW_GROUP * q.y; }

// What pass 3 knows of a pixel's shadow ray from its group (shadow_hint.glsl): the leader's shadow
// itself, or a follower's parts (for rays near the leader's) and witness, or nothing.
ShadowHint shadowHintOfGroup(ivec2 pixel) {
    int g = groupIndex(pixel / SHADOW_GROUP), place = placeInGroup(pixel);
    ShadowHint hint = NO_SHADOW_HINT;
    int leader = shadowGroups[g].leader;
    if (place == leader) {
        hint.known = shadowGroups[g].light;
    } else if (leader >= 0) {
        hint.start = shadowGroups[g].start;
        hint.stop = shadowGroups[g].stop;
        hint.ratio = shadowGroups[g].ratio;
        hint.witness = shadowGroups[g].blockedAt;
        hint.near = shadowGroups[g].origin;
        hint.nearDir = shadowGroups[g].dir;
    }
    return hint;
}
