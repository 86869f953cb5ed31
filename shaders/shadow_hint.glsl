#ifndef SHADOW_HINT_GLSL
#define SHADOW_HINT_GLSL
// What pass 3 knows of light 0's shadow ray before marching it: the parts between the fractions
// start[k] and stop[k] of its way are clear, all of the rest if stop[k] >= 1 (shadow_bundle.comp:
// k = 0 the fine bundle, 1 the coarse one, which begins about where the fine one ends; ratio[k] is
// the smallest DE / distance seen on the bundle's axis). A ray jumps over a bundle's part without
// spending any of its own steps there (docs/shadow-bundles.md). Zeros: nothing known.
struct ShadowHint { vec2 start; vec2 stop; vec2 ratio; };
const ShadowHint NO_SHADOW_HINT = ShadowHint(vec2(0.0), vec2(0.0), vec2(1e30));
#endif
