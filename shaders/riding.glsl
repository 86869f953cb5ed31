// The riding test (thesis chapter 4, derived anew in app/reference/riding.py, which mirrors this file).
// The primary ray is the axis; ball j has centre t_j on it and radius r_j = DE there.
// A secondary ray at angle theta from the axis is the line h = x tan(theta) in its meridian plane.

// Whether a secondary ray inside ball (tPrev, rPrev) stays inside the union through ball
// (tCur, rCur): it must cross their radical plane inside the neck circle (x_n, h_n).
bool neckPasses(float tPrev, float rPrev, float tCur, float rCur, float sinTheta, float cosTheta) {
    float d = tCur - tPrev;
    if (d <= 0.0) return false;
    float m = (rCur * rCur - (d - rPrev) * (d - rPrev)) / (2.0 * d);   // rPrev - a, no cancellation
    if (m >= 2.0 * rPrev) return true;    // ball j-1 lies inside ball j
    if (m <= 0.0) return false;           // no proper intersection
    float hNeck = sqrt(m * (2.0 * rPrev - m));
    float xNeck = tPrev + rPrev - m;
    return xNeck * sinTheta <= hNeck * cosTheta;
}

// Ray parameter at which the secondary ray leaves ball (t, r); -1 if it never enters it.
float farExit(float t, float r, float sinTheta, float cosTheta) {
    float disc = r * r - (t * sinTheta) * (t * sinTheta);
    return disc < 0.0 ? -1.0 : t * cosTheta + sqrt(disc);
}

// sin(theta) between the rays through image-plane points p and p + delta (camera basis (r,u,f),
// unnormalised directions (x, y, 1)); a cross product, so no cancellation for tiny angles.
float sinThetaBetween(vec2 p, vec2 delta) {
    vec3 c = vec3(-delta.y, delta.x, p.x * delta.y - p.y * delta.x);
    return length(c) / (length(vec3(p, 1.0)) * length(vec3(p + delta, 1.0)));
}

