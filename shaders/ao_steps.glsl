// Eq. 5.1's fake ambient occlusion from the view ray's step count: 1 - steps / max steps (AO_STEPS,
// the thesis look). A pixel's step count depends on where its march began, so with the accelerated
// method (pixels starting at their ring's riding distance) the acceleration blocks show in it.
// Provides: float ambientOcclusion(real3 p, vec3 normal, float t, int steps), and AO_ZERO_AT_MAX_STEPS:
// the term is exactly 0 for a view ray that used all uMaxSteps steps. Requires: march.glsl (uMaxSteps).

#define AO_ZERO_AT_MAX_STEPS

float ambientOcclusion(real3 p, vec3 normal, float t, int steps) {
    return 1.0 - float(steps) / float(uMaxSteps);
}
