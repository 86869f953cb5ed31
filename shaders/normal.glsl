// The shading normal at a hit point (pass 3, and the shadow groups' leaders: shadow_groups.comp).
// Requires: fractal.glsl (DE), precision.glsl.

uniform float uPixelAngle;         // pixel footprint per unit distance: 2 tan(fov/2) / height

// Listing 5.2's forward difference; its centre tap n = DE(p) is pass 2's last evaluation, so 3 new
// taps. Offset e is a pixel's footprint at distance t (no finer detail is resolved there), floored
// at a few ulps of |p| (of the precision in use) so the differences stay exact.
vec3 calculateNormal(real3 p, float t, vec3 viewDir, float n) {
    real e = max(t * uPixelAngle, 4.0 * REAL_EPSILON * max(1.0, length(p)));
    real3 grad = real3(DE(p + real3(e, 0.0, 0.0)) - n,
                       DE(p + real3(0.0, e, 0.0)) - n,
                       DE(p + real3(0.0, 0.0, e)) - n);
    real len = length(grad);
    return len > 0.0 ? vec3(grad / len) : -viewDir;   // flat DE (deep inside): face the eye
}
