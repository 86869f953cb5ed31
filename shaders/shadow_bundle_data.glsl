// Shadow bundles (shadow_bundle.comp writes, shade.glsl reads; docs/shadow-bundles.md), at two
// levels: a bundle per SHADOW_BUNDLE_SIZE^2 tile of pixels, and a coarse one per
// (SHADOW_BUNDLE_SIZE x SHADOW_BUNDLE_COARSE)^2 tile. For every shadow ray of its tile a bundle knows
// the part between the fractions (start, stop) of its way to light 0 to pass no hit test; stop >= 1
// means the rest of the way is clear. ratio is the smallest DE / distance seen on the bundle's axis
// (soft shadows). start >= stop: no bundle. pad keeps a bundle 32 bytes, the stride app/gpu/renderer.py
// allocates and reads.
// Requires: SHADOW_BUNDLE_SIZE, SHADOW_BUNDLE_COARSE.

struct ShadowBundle { float start; float stop; float ratio; float pad[5]; };
const ShadowBundle NO_BUNDLE = ShadowBundle(0.0, 0.0, 1e30, float[5](0.0, 0.0, 0.0, 0.0, 0.0));
layout(std430, binding = 3) buffer ShadowBundles { ShadowBundle shadowBundles[]; };
uniform ivec2 uBundleTiles;         // fine tiles per row, and the index of the first coarse tile
uniform int uCoarseBundlesPerRow;

int bundleIndex(ivec2 pixel, bool coarse) {
    if (coarse) {
        ivec2 tile = pixel / (SHADOW_BUNDLE_SIZE * SHADOW_BUNDLE_COARSE);
        return uBundleTiles.y + tile.y * uCoarseBundlesPerRow + tile.x;
    }
    ivec2 tile = pixel / SHADOW_BUNDLE_SIZE;
    return tile.y * uBundleTiles.x + tile.x;
}
ShadowBundle shadowBundleOfPixel(ivec2 pixel, bool coarse) { return shadowBundles[bundleIndex(pixel, coarse)]; }
