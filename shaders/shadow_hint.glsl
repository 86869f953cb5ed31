#ifndef SHADOW_HINT_GLSL
#define SHADOW_HINT_GLSL
// What pass 3 knows of light 0's shadow ray before marching it (shade.glsl shadowCalc).
// Requires: march.glsl (MARCH_PARTS, PartVector).
//   start, stop, ratio  up to MARCH_PARTS parts [start[k], stop[k]) of the ray known clear, with the
//                       smallest DE / distance seen in each (soft shadows); the ray jumps over them
//                       without spending any of its own steps there. Shadow bundles
//                       (shadow_bundle.comp) give them in fractions of the way to the light (alongTheWay;
//                       k = 0 the fine bundle, 1 the coarse one; stop >= 1: all of the rest is clear),
//                       the shadow groups' leader rays (shadow_groups.comp) in the ray's own parameter.
//   near, nearDir       the parts hold only for a ray whose origin lies within near.w of near.xyz and
//                       whose direction within nearDir.w of nearDir.xyz (a group's leader's ray);
//                       near.w < 0: for any (the bundles' parts hold for every ray of their tile)
//   known               >= 0: the shadow itself, the light a shadow group's leader marched for this pixel
//   witness             > 0: where one DE evaluation on the ray may prove it blocked (a group's leader
//                       was blocked there); no proof of the contrary, the ray marches as if it were 0
// NO_SHADOW_HINT: nothing known.
struct ShadowHint {
    PartVector start; PartVector stop; PartVector ratio; bool alongTheWay; vec4 near; vec4 nearDir; float known; float witness;
};
const ShadowHint NO_SHADOW_HINT = ShadowHint(PartVector(0.0), PartVector(0.0), PartVector(1e30), false, vec4(-1.0), vec4(-1.0),
                                             -1.0, 0.0);
#endif
