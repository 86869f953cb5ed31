// No ambient occlusion term (AO_NONE): the lights alone.
// Provides: float ambientOcclusion(real3 p, vec3 normal, float t, int steps).

float ambientOcclusion(real3 p, vec3 normal, float t, int steps) {
    return 1.0;
}
