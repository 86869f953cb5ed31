// Distance-estimated ray marching (Hart et al.; thesis section 2.2) with the stop criterion of
// Eq. 5.4: a ray stops where DE < alpha * (distance travelled from its origin).
// Provides: the hit test isHit, the bounding balls of the hit region, and the one sphere-tracing loop
// (sphere_trace.glsl) with its hooks (MarchHooks): sphereTrace in the precision of the build, and the
// plain march(). Requires: real DE(real3) (precision.glsl: float, or double with PRECISION_DOUBLE),
// and float DEFloat(vec3) in a double build with SHADOW_FLOAT_TAIL (fractals/mandelbulb.glsl). The
// ball tests below are float: they bound where a ray can hit, to a relative precision nothing needs
// more of.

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

// Eq. 5.4's hit test, the one place it is written: the march from the ray's origin stops where the DE
// falls below alpha times the distance travelled. Every march, pass 1's and the bundles' included,
// asks it. In a double build the float parts (the soft shadow's float t, the shadow rays' float tail,
// the bundles' axes) have the same test in float; in a float build real and rayReal are float.
bool isHit(real d, float alpha, rayReal t) { return d < alpha * t; }
#ifdef PRECISION_DOUBLE
bool isHit(float d, float alpha, float t) { return d < alpha * t; }
#endif

// The hooks of the sphere-tracing loop (sphere_trace.glsl says when each runs), as bits of its
// `hooks` argument, and the state they keep.
const int MARCH_PLAIN = 0;
const int MARCH_CANDIDATE = 1;   // the best candidate: the evaluated point of smallest DE / t
const int MARCH_PENUMBRA = 2;    // the soft shadow's darkest penumbra term k DE / t
const int MARCH_SKIPS = 4;       // jumps over parts of the ray known clear (shadow bundles, shadow groups)
const int MARCH_COVER = 8;       // records the parts its DE balls prove clear for nearby rays (shadow groups)

// MARCH_SKIPS takes up to this many parts, MARCH_COVER records up to this many; PartVector has a
// component per part. Two: a shadow bundle's fine and coarse part, and for the shadow groups more
// parts save little and cost registers in every shadow ray's loop (docs/what-we-tried.md).
#define MARCH_PARTS 2
#define PartVector vec2

struct MarchHooks {
    float candidateEnd;   // MARCH_CANDIDATE: candidates count in (0, candidateEnd] only
    float bestRatio;      //   the best candidate's DE / t (3e38: none yet)
    rayReal bestT;        //   its ray parameter (-1: none)
    real bestD;           //   its DE
    float penumbraK;      // MARCH_PENUMBRA: k, the penumbra's sharpness
    float penumbra;       //   the smallest k DE / t so far (1: none darker)
    PartVector skipStart;       // MARCH_SKIPS: the parts [skipStart[i], skipStop[i]) of the ray are clear
    PartVector skipStop;
    PartVector skipRatio;       //   the smallest DE / t within each part (for the penumbra)
    float coverOffset;    // MARCH_COVER: the nearby rays' points lie within coverOffset + coverTurn t
    float coverTurn;      //   of this ray's point at t (shaders/shadow_groups.comp)
    PartVector coverBalls;      //   the DE balls merged into each recorded part (skipStart/Stop/Ratio hold them)
    vec4 part;            //   the part being merged: (start, stop, ratio, balls); balls 0: none
    float coverFloor;     //   no part starts before it (a ball the nearby rays must evaluate themselves)
};
const MarchHooks NO_HOOKS = MarchHooks(-1.0, 3.0e38, rayReal(-1.0), real(0.0), 0.0, 1.0,
                                       PartVector(0.0), PartVector(0.0), PartVector(1e30), 0.0, 0.0, PartVector(0.0), vec4(0.0), 0.0);

// MARCH_CANDIDATE: the evaluated point (t, d) of a ray that did not hit, kept if it is the point of
// smallest DE / t so far (Keinert et al., "Enhanced Sphere Tracing", 2014: the best candidate).
void keepCandidate(inout MarchHooks h, rayReal t, real d) {
    if (t > 0.0 && t <= h.candidateEnd && d < h.bestRatio * t) {
        h.bestRatio = float(d / t);
        h.bestT = t;
        h.bestD = d;
    }
}

#include "march_cover.glsl"

// sphereTrace: real positions, t and DE (double with PRECISION_DOUBLE, else float).
#define TRACE_FUNCTION sphereTrace
#define TRACE_ORIGIN real3
#define TRACE_T rayReal
#define TRACE_D real
#define TRACE_DE(p) DE(p)
#include "sphere_trace.glsl"

#ifdef PRECISION_DOUBLE
// sphereTraceFloatParameter: double positions, float t and DE; the soft shadow's march in a double
// build (soft_shadow.glsl: its penumbra term has no threshold to hide a float position's rounding
// behind, so its points stay double).
#define TRACE_FUNCTION sphereTraceFloatParameter
#define TRACE_ORIGIN real3
#define TRACE_T float
#define TRACE_D float
#define TRACE_DE(p) float(DE(p))
#include "sphere_trace.glsl"
#else
#define sphereTraceFloatParameter sphereTrace
#endif

#if defined(PRECISION_DOUBLE) && defined(SHADOW_FLOAT_TAIL)
// sphereTraceFloat: float positions, t and DE (DEFloat); the far part of a double build's shadow
// rays (shadow_march.glsl).
#define TRACE_FUNCTION sphereTraceFloat
#define TRACE_ORIGIN vec3
#define TRACE_T float
#define TRACE_D float
#define TRACE_DE(p) DEFloat(p)
#include "sphere_trace.glsl"
#endif

// The plain march: sphereTrace without hooks. Marches from parameter t, with `steps` DE evaluations
// already spent, until a hit, tEnd, or maxSteps. On return t and steps describe where it stopped, and
// d is the DE at t if the ray hit (its last evaluation). A ray out of steps misses.
// Origin and d are real, t is rayReal: at a deep zoom t is tiny against |origin|, and origin + t dir
// must keep it.
bool march(real3 origin, vec3 dir, float tEnd, float alpha, int maxSteps,
           inout rayReal t, inout int steps, out real d) {
    MarchHooks h = NO_HOOKS;
    return sphereTrace(origin, dir, tEnd, alpha, maxSteps, MARCH_PLAIN, h, t, steps, d);
}
