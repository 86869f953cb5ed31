#version 430
// Pass 2 as a compute pass: marchPixel for every pixel, stored into the march image. On GPUs that run
// fragment shaders on only part of the chip (an H100: 4 of 132 SMs) this is the fast path.

#include "camera.glsl"
#include "compute_pixel.glsl"
#include "fractal.glsl"
#include "march.glsl"
#include "exhausted_best.glsl"
#include "hit_refine.glsl"
#include "de_counter.glsl"
#ifdef ACCELERATED
#include "accel_data.glsl"
#endif
#include "march_pixel.glsl"

layout(rgba32f, binding = 0) uniform writeonly image2D uMarchImage;

void main() {
    ivec2 pixel;
    if (!computePixel(pixel)) return;
    imageStore(uMarchImage, texelOfPixel(pixel), marchPixel(pixel));
    countDEEvaluations(pixel.y * uImageSize.x + pixel.x);
}
