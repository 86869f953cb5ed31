#version 430
// Pass 3: colour from pass 2's (t, steps, hit). Output: RGB and alpha = 1 on the bulb, 0 on the background.

#include "camera.glsl"
#include "fragment_pixel.glsl"
#include "de.glsl"
#include "march.glsl"
#include "shade.glsl"
#include "de_counter.glsl"

uniform sampler2D uMarch;    // pass 2 output, same size as this pass
out vec4 outColor;

void main() {
    ivec2 pixel = fragmentPixel();
    vec4 m = texelFetch(uMarch, ivec2(gl_FragCoord.xy), 0);
    vec3 dir = rayDirection(imagePlane(vec2(pixel) + 0.5));
    if (m.z > 0.5) {
        outColor = vec4(clamp(shadeHit(uEye + m.x * dir, dir, m.x, int(m.y)), 0.0, 1.0), 1.0);
    } else {
        outColor = vec4(background(dir), 0.0);
#if defined(SHADOWS) && defined(DISABLE_MISS_SKIP)
        // benchmarks only: a missed pixel marches light 0's shadow ray too (from where its view ray
        // stopped), to measure what skipping it saves; scaling by 1 - 1e-30 s changes no colour
        // but keeps the compiler from dropping the march
        outColor.rgb *= 1.0 - 1e-30 * shadowCalc(uEye + m.x * dir, -dir, uAlpha * m.x);
#endif
    }
    countDEEvaluations(pixel.y * uImageSize.x + pixel.x);
}
