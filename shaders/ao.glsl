// The ambient-occlusion term of pass 3, chosen at compile time (app/model/shading.py): AO_STEPS
// (Eq. 5.1, the thesis look), AO_DE or AO_NONE. Provides: float ambientOcclusion(real3 p, vec3 normal,
// float t, int steps), and bool paintedBlack(int steps) (below). Requires: fractal.glsl, march.glsl.

#if defined(AO_DE)
#include "ao_de.glsl"
#elif defined(AO_NONE)
#include "ao_none.glsl"
#elif defined(AO_STEPS)
#include "ao_steps.glsl"
#else
#error one of AO_STEPS, AO_DE and AO_NONE must be defined (app/model/shading.py shading_defines)
#endif

// Whether pass 3 paints a hit pixel black without a normal or a shadow ray: its view ray used every
// step and the AO term is then exactly 0 (AO_ZERO_AT_MAX_STEPS). DISABLE_BLACK_SKIP (benchmarks
// only) shades it all the same.
bool paintedBlack(int steps) {
#if defined(AO_ZERO_AT_MAX_STEPS) && !defined(DISABLE_BLACK_SKIP)
    return steps >= uMaxSteps;
#else
    return false;
#endif
}
