// The power-p Mandelbulb distance estimator: Listing 2.1 of the thesis (after Christensen),
// with its failure modes fixed at the source (see app/reference/de.py, which mirrors this file).
// Provides (the contract of shaders/fractal.glsl): real DE(real3 pos), a lower bound on the distance
// from pos to the bulb (world units), bool inFarField(real3 pos), uBoundRadius.
// Counts evaluations into gDEEvaluations and iterations into gDEIterations when
// COUNT_DE_EVALUATIONS is defined (benchmark builds).
// POWER_INTEGER (an integer power, compiled in) takes the trig-free power map of bulb_power.glsl;
// ITERATIONS compiles the iteration count in. Without them both are uniforms.
// PRECISION_DOUBLE (precision.glsl): positions, the iteration and the DE in double, its log too
// (log_double.glsl). Non-integer powers need double transcendentals: PRECISION_DOUBLE requires
// POWER_INTEGER. With SHADOW_FLOAT_TAIL a double build also gets float DEFloat(vec3).

#include "precision.glsl"

// |z| of an iterate from |z|^2: in float the built-in square root; in double r^2 times its inverse
// square root (a double square root is a longer sequence of fused multiply-adds;
// shaders/fractals/bulb_power.glsl takes rho the same way)
float radiusFromSquare(float r2) { return sqrt(r2); }
double radiusFromSquare(double r2) { return r2 > 0.0 ? r2 * inversesqrt(r2) : 0.0LF; }

#ifdef PRECISION_DOUBLE
#ifndef POWER_INTEGER
#error PRECISION_DOUBLE needs an integer power (POWER_INTEGER): GLSL has no double acos, atan, pow, sin, cos
#endif
#include "log_double.glsl"
#define logReal logDouble
#else
#define logReal log
#endif
#ifdef POWER_INTEGER
#include "fractals/bulb_power.glsl"
const float bulbPower = float(POWER_INTEGER);
#else
uniform float uPower;        // exponent p (Eq. 2.2)
#define bulbPower uPower
#endif
#ifdef ITERATIONS
const int bulbIterations = ITERATIONS;
#else
uniform int   uIterations;   // FRACTAL_MAX_ITERATIONS
#define bulbIterations uIterations
#endif
uniform float uEscapeRadius; // the bailout, raised to uFarRadius and capped at 10^(18/p) (app/reference/de.py radii)
// R = 2^(1/(p-1)), the far radius the bailout clamped to [1.5 R, 2 R] (docs/de-far-field.md): far
// away, 0.5 log(r) r / dr over-estimates (0.5 |p| log |p| with no iteration at all)
#include "fractals/far_field.glsl"

#include "fractals/mandelbulb_de.glsl"

#if defined(PRECISION_DOUBLE) && defined(SHADOW_FLOAT_TAIL)
// float DEFloat(vec3): the same DE in float, for the far part of the double build's shadow rays
// (shadow_march.glsl), where the hit threshold is far above float's rounding
#undef real
#undef real2
#undef real3
#undef logReal
#define real float
#define real2 vec2
#define real3 vec3
#define logReal log
#define DE DEFloat
#define inFarField inFarFieldFloat
bool inFarField(vec3 pos) { return length(pos) > uFarRadius; }
#include "fractals/bulb_power.glsl"
#include "fractals/mandelbulb_de.glsl"
#undef DE
#undef inFarField
#undef real
#undef real2
#undef real3
#undef logReal
#define real double
#define real2 dvec2
#define real3 dvec3
#define logReal logDouble
#endif
