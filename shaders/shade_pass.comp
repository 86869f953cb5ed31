#version 430
// Pass 3 as a compute pass: shadePixel for every pixel, from the march image into the colour image.

#include "camera.glsl"
#include "compute_pixel.glsl"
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
#ifdef SHADOW_GROUPS
#include "shadow_group_data.glsl"
#endif
#include "shade_pixel.glsl"

uniform sampler2D uMarch;    // pass 2 output
layout(rgba32f, binding = 1) uniform writeonly image2D uColorImage;

void main() {
    ivec2 pixel;
    if (!computePixel(pixel)) return;
    ivec2 texel = texelOfPixel(pixel);
    imageStore(uColorImage, texel, shadePixel(pixel, texelFetch(uMarch, texel, 0)));
    countDEEvaluations(pixel.y * uImageSize.x + pixel.x);
}
