#version 430
// Pass 2 as a full-screen fragment pass (the thesis' design): marchPixel for every fragment.
// Output: (t, steps, hit, DE at t), see march_pixel.glsl.

#include "camera.glsl"
#include "fragment_pixel.glsl"
#include "fractal.glsl"
#include "march.glsl"
#include "exhausted_best.glsl"
#include "hit_refine.glsl"
#include "de_counter.glsl"
#ifdef ACCELERATED
#include "accel_data.glsl"
#endif
#include "march_pixel.glsl"

out vec4 outMarch;

void main() {
    ivec2 pixel = fragmentPixel();
    outMarch = marchPixel(pixel);
    countDEEvaluations(pixel.y * uImageSize.x + pixel.x);
}
