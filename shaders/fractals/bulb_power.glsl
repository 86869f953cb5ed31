// The Mandelbulb's power map z -> z^p (Eq. 2.3) for an integer p = POWER_INTEGER, without
// transcendentals. With r = |z|, rho = |(x, y)|, theta = acos(z / r), phi = atan(y, x):
//   z + i rho = r e^{i theta}        so  (z + i rho)^p = r^p (cos p theta, sin p theta)
//   (x + i y) / rho = e^{i phi}      so  ((x + i y) / rho)^p = (cos p phi, sin p phi)
// and Eq. 2.3's r^p (sin p theta cos p phi, sin p theta sin p phi, cos p theta) follows from
// complex products alone. On the polar axis (rho = 0) phi = 0, as in the trig path.
//
// Each power is the square of its base, taken from rho^2 = x^2 + y^2 rather than from rho, raised to
// p / 2 (times the base once more for an odd p):
//   (z + i rho)^2 = (z^2 - rho^2, 2 z rho)    and    ((x + i y) / rho)^2 = (x^2 - y^2, 2 x y) / rho^2.
// For an even p the azimuth thus needs no square root, and rho's rounding enters the polar power
// once (in 2 z rho) instead of being raised to the p-th power with the base; r^(p-1) for the
// derivative is (r^2)^((p-1)/2), times r for an even p. docs/rendering/measurements.md ("The DE's
// error in float") measures what each rounding costs. Only +, *, / and square roots: it runs in
// double as it is (real: precision.glsl).
// Requires: POWER_INTEGER (2..16), precision.glsl.

real2 complexMul(real2 a, real2 b) {
    return real2(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

#ifndef BULB_POWER_BITS
#define BULB_POWER_BITS
// Binary exponentiation by a compile-time exponent E (1..8), written out for its four bits: the
// conditions are constants, so each power compiles to its squarings and products alone. (A loop
// over the bits computes the same, but the GLSL compilers tried leave it a loop with its branches.)
// The lowest set bit takes the power itself rather than 1 x it.
#define POWER_TAKE(E, bit, result, a, times) \
    if (((E) & (bit)) != 0) result = ((E) & -(E)) == (bit) ? (a) : times(result, a)
#define POWER_SQUARE(E, bit, a, times) if ((E) >= (bit)) a = times(a, a)
#define POWER_BY(E, result, a, times)                                          \
    POWER_TAKE(E, 1, result, a, times);                                        \
    POWER_SQUARE(E, 2, a, times); POWER_TAKE(E, 2, result, a, times);          \
    POWER_SQUARE(E, 4, a, times); POWER_TAKE(E, 4, result, a, times);          \
    POWER_SQUARE(E, 8, a, times); POWER_TAKE(E, 8, result, a, times)
#define POWER_HALF (POWER_INTEGER / 2)
#define POWER_ODD ((POWER_INTEGER & 1) != 0)
#define POWER_MINUS_ONE_HALF ((POWER_INTEGER - 1) / 2)
#define realMul(a, b) ((a) * (b))

// rho = |(x, y)| and 1 / rho^2 (0 on the polar axis). In float a square root and a reciprocal, one
// special-function instruction each. In double, where each of them is a sequence of fused
// multiply-adds, both from one inverse square root.
float azimuthRadius(float rho2, out float inverseRho2) {
    inverseRho2 = rho2 > 0.0 ? 1.0 / rho2 : 0.0;
    return sqrt(rho2);
}
double azimuthRadius(double rho2, out double inverseRho2) {
    double inverse = rho2 > 0.0 ? inversesqrt(rho2) : 0.0LF;
    inverseRho2 = inverse * inverse;
    return rho2 * inverse;
}
#endif

// a^p from a^2 (aSquared) and a (used for an odd p only)
real2 complexPowFromSquare(real2 aSquared, real2 a) {
    real2 result = real2(1.0, 0.0);
    POWER_BY(POWER_HALF, result, aSquared, complexMul);
    return POWER_ODD ? complexMul(result, a) : result;
}

// r^(p - 1), for the derivative's chain rule, from r and r^2
real radiusPowerMinusOne(real r, real r2) {
    real result = 1.0;
#if POWER_INTEGER > 2
    POWER_BY(POWER_MINUS_ONE_HALF, result, r2, realMul);
#endif
    return POWER_ODD ? result : result * r;
}

real3 bulbPowerInteger(real3 z) {
    real rho2 = dot(z.xy, z.xy);
    real inverseRho2;
    real rho = azimuthRadius(rho2, inverseRho2);
    real2 polar = complexPowFromSquare(real2(z.z * z.z - rho2, 2.0 * z.z * rho), real2(z.z, rho));
    // on the polar axis (x, y) = 0: the azimuth (1, 0), phi = 0
    real2 azimuthSquared = rho2 > 0.0 ? real2(z.x * z.x - z.y * z.y, 2.0 * z.x * z.y) * inverseRho2
                                      : real2(1.0, 0.0);
    real2 azimuth = complexPowFromSquare(azimuthSquared, rho2 > 0.0 ? z.xy * (rho * inverseRho2)
                                                                    : real2(1.0, 0.0));
    return real3(polar.y * azimuth.x, polar.y * azimuth.y, polar.x);
}
