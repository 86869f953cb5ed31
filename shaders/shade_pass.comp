#version 430
// Pass 3 as a compute pass: shadePixel for every pixel, from the march image into the colour image
// (with SHADOW_GROUPS, after the work group's shadow groups' leaders: shadow_group.glsl).

#include "camera.glsl"
#ifndef SHADOW_GROUPS
#include "compute_pixel.glsl"
#endif
#include "fractal.glsl"
#include "march.glsl"
#include "soft_shadow.glsl"
#include "ao.glsl"
#include "shade.glsl"
#include "orbit_trap.glsl"
#include "srgb.glsl"
#include "de_counter.glsl"
#ifdef SHADOW_BUNDLES
#include "shadow_bundle_data.glsl"
#endif
uniform sampler2D uMarch;    // pass 2 output
#ifdef SHADOW_GROUPS
// the work group's layout, and its shadow groups' leaders
#include "shadow_group.glsl"
#endif
#include "shade_pixel.glsl"

layout(rgba32f, binding = 1) uniform writeonly image2D uColorImage;

void main() {
    ivec2 pixel;
#ifdef SHADOW_GROUPS
    bool inside = groupPixel(pixel);
    leadGroups();             // every invocation takes part in its barrier
    if (!inside) return;
#else
    if (!computePixel(pixel)) return;
#endif
    ivec2 texel = texelOfPixel(pixel);
    imageStore(uColorImage, texel, shadePixel(pixel, texelFetch(uMarch, texel, 0)));
    countDEEvaluations(pixel.y * uImageSize.x + pixel.x);
}
