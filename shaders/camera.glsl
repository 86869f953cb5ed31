// Pixel rays, in the README's convention (app/camera.py mirrors it).
// Pixels are (i, j) with j counted from the top row of the saved image; centres at +0.5.

uniform vec3  uEye;          // world position of the eye
uniform vec3  uForward;      // f = normalize(target - eye)
uniform vec3  uRight;        // r = normalize(cross(f, up))
uniform vec3  uUp;           // u = cross(r, f)
uniform float uTanHalfFov;   // tan(vertical fov / 2)
uniform ivec2 uImageSize;    // full image, pixels (a tile is drawn through the viewport)

// Image-plane coordinates (x, y) of a pixel position; the unnormalised ray is f + x r + y u.
vec2 imagePlane(vec2 pixel) {
    vec2 size = vec2(uImageSize);
    return vec2((2.0 * pixel.x / size.x - 1.0) * (size.x / size.y) * uTanHalfFov,
                (1.0 - 2.0 * pixel.y / size.y) * uTanHalfFov);
}

vec3 rayDirection(vec2 plane) {
    return normalize(uForward + plane.x * uRight + plane.y * uUp);
}
