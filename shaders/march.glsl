// Distance-estimated ray marching (Hart et al.; thesis section 2.2) with the stop criterion of
// Eq. 5.4: a ray stops where DE < alpha * (distance travelled from its origin).
// Requires: real DE(real3) (precision.glsl: float, or double with PRECISION_DOUBLE). The ball
// tests below are float: they bound where a ray can hit, to a relative precision nothing needs more of.

uniform int   uMaxSteps;        // FRACTAL_MAX_RAY_STEPS
uniform float uAlpha;           // FRACTAL_EPSILON_ALPHA
uniform float uBoundingRadius;  // bounding ball for skipping rays: bound radius x margin
uniform float uHitBoundRatio;   // outside the bounding ball DE >= uHitBoundRatio x (|p| - R)

// Radius of a ball holding every point where a ray from `origin` can pass the hit test
// DE < alpha t (docs/de-far-field.md): outside uBoundingRadius, DE >= k (|p| - R) with
// k = uHitBoundRatio, and t <= |p| + |origin|, so a hit point has k (|p| - R) < alpha (|p| + |origin|).
float hitRegionRadius(vec3 origin, float alpha) {
    float a = alpha / uHitBoundRatio;
    if (a >= 0.999) return 1000.0 * uBoundingRadius;
    float radius = 1.001 * (uBoundRadius + a * length(origin)) / (1.0 - a);   // 1.001: float32 rounding
    return clamp(radius, uBoundingRadius, 1000.0 * uBoundingRadius);
}

// Parameter interval [tIn, tOut] of the ray inside the ball of `radius` about the origin; false if
// it misses the ball.
bool ballInterval(vec3 origin, vec3 dir, float radius, out float tIn, out float tOut) {
    float b = dot(origin, dir);
    float c = dot(origin, origin) - radius * radius;
    float disc = b * b - c;
    if (disc < 0.0) return false;
    float s = sqrt(disc);
    tIn = max(0.0, -b - s);
    tOut = -b + s;
    return tOut >= 0.0;
}

// Parameter interval of a ray from `origin` with hit threshold `alpha` inside the ball of its hit
// region; false if it misses it. A ray that misses the ball cannot hit and costs no DE evaluation,
// and beyond tOut it cannot hit either, so the skip leaves every image as it is without it.
// DISABLE_BOUNDING_SKIP (benchmarks only) keeps every ray, bounded by a far ball of 1000 R.
bool boundingInterval(vec3 origin, vec3 dir, float alpha, out float tIn, out float tOut) {
#ifdef DISABLE_BOUNDING_SKIP
    return ballInterval(origin, dir, 1000.0 * uBoundingRadius, tIn, tOut);
#else
    return ballInterval(origin, dir, hitRegionRadius(origin, alpha), tIn, tOut);
#endif
}

// A view ray (hit threshold uAlpha).
bool boundingInterval(vec3 origin, vec3 dir, out float tIn, out float tOut) {
    return boundingInterval(origin, dir, uAlpha, tIn, tOut);
}

// Marches from parameter t, with `steps` DE evaluations already spent, until a hit, tEnd, or
// maxSteps. On return t and steps describe where it stopped, and d is the DE at t if the ray hit
// (its last evaluation). A ray out of steps misses.
// Origin and d are real, t is rayReal: at a deep zoom t is tiny against |origin|, and origin + t dir
// must keep it.
bool march(real3 origin, vec3 dir, float tEnd, float alpha, int maxSteps,
           inout rayReal t, inout int steps, out real d) {
    d = 0.0;
    while (steps < maxSteps) {
        d = DE(origin + t * dir);
        steps++;
        if (d < alpha * t) return true;
        t += rayReal(d);
        if (t > tEnd) return false;
    }
    return false;
}
