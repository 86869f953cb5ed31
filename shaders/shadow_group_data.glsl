// Shadow groups (shadow_groups.comp writes, pass 3 reads; docs/rendering/shadows.md, "Shared shadow
// rays"): per SHADOW_GROUP x SHADOW_GROUP group of pixels, the shading normals of its pixels and what
// its leader's shadow ray found for the others, its followers. A group is SHADOW_GROUP_BYTES bytes, the
// stride app/gpu/renderer.py allocates.
// Requires: march.glsl (MARCH_PARTS), SHADOW_GROUP.

#include "shadow_hint.glsl"

#define GROUP_PIXELS (SHADOW_GROUP * SHADOW_GROUP)

struct ShadowGroup {
    vec4 start, stop, ratio;   // parts [start, stop) of every follower's ray known clear, in its own
                               // parameter, and the smallest DE / t a follower can have in each
    float light;               // the leader's shadow
    float blockedAt;           // where the leader's ray hit (0: it did not)
    int leader;                // the leader's place in the group, x + SHADOW_GROUP y (-1: none)
    int followers;             // bit i: pixel i of the group may use the parts and the witness
    vec4 normal[GROUP_PIXELS]; // the shading normal of each pixel (w = 1) where pass 3 needs one (w = 0: none)
};
layout(std430, binding = 2) buffer ShadowGroups { ShadowGroup shadowGroups[]; };
uniform int uGroupsPerRow;

int groupIndex(ivec2 group) { return group.y * uGroupsPerRow + group.x; }
int placeInGroup(ivec2 pixel) { ivec2 q = pixel % SHADOW_GROUP; return q.x + SHADOW_GROUP * q.y; }

// The shading normal of a pixel (w = 1), computed by the groups' pass (w = 0: none).
vec4 normalOfGroup(ivec2 pixel) {
    return shadowGroups[groupIndex(pixel / SHADOW_GROUP)].normal[placeInGroup(pixel)];
}

// What pass 3 knows of a pixel's shadow ray from its group (shadow_hint.glsl): the leader's shadow
// itself, or a follower's parts and witness, or nothing.
ShadowHint shadowHintOfGroup(ivec2 pixel) {
    int g = groupIndex(pixel / SHADOW_GROUP), place = placeInGroup(pixel);
    ShadowHint hint = NO_SHADOW_HINT;
    int leader = shadowGroups[g].leader;
    if (place == leader) {
        hint.known = shadowGroups[g].light;
    } else if ((shadowGroups[g].followers & (1 << place)) != 0) {
        hint.start = shadowGroups[g].start;
        hint.stop = shadowGroups[g].stop;
        hint.ratio = shadowGroups[g].ratio;
        hint.witness = shadowGroups[g].blockedAt;
    }
    return hint;
}
