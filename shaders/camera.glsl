// Pixel rays, in the README's convention (app/model/camera.py mirrors it).
// Pixels are (i, j) with j counted from the top row of the saved image; centres at +0.5.

#include "precision.glsl"

uniform real3 uEye;          // world position of the eye (double with PRECISION_DOUBLE)
uniform vec3  uForward;      // f = normalize(target - eye)
uniform vec3  uRight;        // r = normalize(cross(f, up))
uniform vec3  uUp;           // u = cross(r, f)
uniform float uTanHalfFov;   // tan(vertical fov / 2)
uniform ivec2 uImageSize;    // the render targets, pixels (a tile is drawn through the viewport)
// A poster is rendered a tile at a time into tile-sized targets: the targets' pixel (0, 0) is the whole
// image's pixel uPixelOrigin, and rays are built for the whole image of uWholeImageSize. Otherwise
// uPixelOrigin = (0, 0) and uWholeImageSize = uImageSize. Pixel positions passed around the passes
// (and acceleration blocks: uPixelOrigin is a multiple of the block size) are the targets'.
uniform ivec2 uPixelOrigin;
uniform ivec2 uWholeImageSize;
// Antialiasing (app/gpu/antialias.py): every ray of the frame moves by the same subpixel offset, in
// pixels; (0, 0), the pixel centres, otherwise. One offset for all rays keeps pass 1's blocks and
// rings the same geometry, so the acceleration's riding test holds unchanged.
uniform vec2  uJitter;

// Image-plane coordinates (x, y) of a pixel position of the targets; the unnormalised ray is f + x r + y u.
vec2 imagePlane(vec2 pixel) {
    pixel += vec2(uPixelOrigin) + uJitter;
    vec2 size = vec2(uWholeImageSize);
    return vec2((2.0 * pixel.x / size.x - 1.0) * (size.x / size.y) * uTanHalfFov,
                (1.0 - 2.0 * pixel.y / size.y) * uTanHalfFov);
}

// The texel that holds a pixel in the passes' textures (framebuffer rows run bottom-up).
ivec2 texelOfPixel(ivec2 pixel) {
    return ivec2(pixel.x, uImageSize.y - 1 - pixel.y);
}

vec3 rayDirection(vec2 plane) {
    return normalize(uForward + plane.x * uRight + plane.y * uUp);
}
