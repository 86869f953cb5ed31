#version 430
// Pass 3 as a full-screen fragment pass (the thesis' design): shadePixel for every fragment.

#include "camera.glsl"
#include "fragment_pixel.glsl"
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

uniform sampler2D uMarch;    // pass 2 output, same size as this pass
out vec4 outColor;

void main() {
    ivec2 pixel = fragmentPixel();
    outColor = shadePixel(pixel, texelFetch(uMarch, ivec2(gl_FragCoord.xy), 0));
    countDEEvaluations(pixel.y * uImageSize.x + pixel.x);
}
