#version 430
// Pass 2: one view ray per pixel. `classic` marches from the eye; with ACCELERATED every pixel,
// the block's primary one too, starts at its ring's riding distance from pass 1 (section 5.1).
// Output: (t, steps, hit, 0): t = ray parameter where the march stopped (world units).

#include "camera.glsl"
#include "fragment_pixel.glsl"
#include "de.glsl"
#include "march.glsl"
#include "de_counter.glsl"
#ifdef ACCELERATED
#include "accel_data.glsl"
#endif

out vec4 outMarch;

void main() {
    ivec2 pixel = fragmentPixel();
    vec3 dir = rayDirection(imagePlane(vec2(pixel) + 0.5));
    float t = 0.0;
    int steps = 0;
    bool hit = false;
    float tIn, tOut;
    if (boundingInterval(uEye, dir, tIn, tOut)) {
#ifdef ACCELERATED
        const int B = ACCELERATION_BLOCK_SIZE;
        ivec2 block = pixel / B;
        ivec2 offset = pixel - block * B - B / 2;
        int ring = RING_OF_SQUARED_OFFSET[offset.x * offset.x + offset.y * offset.y];
        RayAccelerationData rec = rayAccelerators[block.y * uBlocksPerRow + block.x];
        t = rec.ridingDistance[ring];
        steps = int(rec.ridingSteps[ring]);
        if (t <= tOut)
#endif
        hit = march(uEye, dir, tOut, uAlpha, uMaxSteps, t, steps);
    }
    outMarch = vec4(t, float(steps), hit ? 1.0 : 0.0, 0.0);
    countDEEvaluations(pixel.y * uImageSize.x + pixel.x);
}
