// Compute shaders that do per-pixel work: one invocation per pixel of the tile [uTileOrigin, uTileEnd)
// (image pixels, j from the top).
// Requires: camera.glsl (uImageSize), WORK_GROUP_X and WORK_GROUP_Y.

layout(local_size_x = WORK_GROUP_X, local_size_y = WORK_GROUP_Y) in;

uniform ivec2 uTileOrigin;   // first pixel of the tile
uniform ivec2 uTileEnd;      // one past its last pixel

// The pixel of this invocation; false outside the tile (the dispatch is rounded up to work groups).
bool computePixel(out ivec2 pixel) {
    pixel = uTileOrigin + ivec2(gl_GlobalInvocationID.xy);
    return all(lessThan(pixel, uTileEnd));
}
