// No ambient occlusion term (AO_NONE): the lights alone.
// Provides: float ambientOcclusion(real3 p, vec3 normal, float t, float steps).

float ambientOcclusion(real3 p, vec3 normal, float t, float steps) {
    return 1.0;
}
