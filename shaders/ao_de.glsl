// Ambient occlusion from DE samples along the normal (AO_DE; after Quilez's "multiresolution
// ambient occlusion"): a sample at height h above an open surface sees DE ~ h, other surface within
// reach pulls DE below that, so 1 - DE / (AO_OPEN_RATIO h) is the sample's occlusion. It depends
// on the hit point only, not on how the march reached it, so classic and accel shade alike.
// The samples reach AO_REACH x t: a fixed fraction of the view distance, so the term looks the same
// at any resolution and follows a close-up's finer detail. Cost: AO_SAMPLES DE evaluations per hit
// pixel. docs/ao.md derives it and gives how the constants were chosen.
// Provides: float ambientOcclusion(real3 p, vec3 normal, float t, int steps) (p real: precision.glsl;
// the samples are DEs at real points, the term float). Requires: fractal.glsl.

const int   AO_SAMPLES = 5;
const float AO_REACH = 0.1;       // farthest sample, per unit distance from the eye
const float AO_FALLOFF = 0.7;     // weight of each sample relative to the one before (nearer counts more)
// DE / h at which a sample counts as open: Listing 2.1's estimate is a lower bound, about half the
// distance near the set; 0.5 keeps the mean brightness of hits within ~3 % of Eq. 5.1's (docs/ao.md)
const float AO_OPEN_RATIO = 0.5;

float ambientOcclusion(real3 p, vec3 normal, float t, int steps) {
    float occlusion = 0.0, weight = 1.0, total = 0.0;
    for (int i = 1; i <= AO_SAMPLES; i++) {
        float h = AO_REACH * t * float(i) / float(AO_SAMPLES);
        occlusion += weight * clamp(1.0 - float(DE(p + h * normal)) / (AO_OPEN_RATIO * h), 0.0, 1.0);
        total += weight;
        weight *= AO_FALLOFF;
    }
    return 1.0 - occlusion / total;
}
