// The Mandelbulb's power map z -> z^p (Eq. 2.3) for an integer p = POWER_INTEGER, without
// transcendentals. With r = |z|, rho = |(x, y)|, theta = acos(z / r), phi = atan(y, x):
//   z + i rho = r e^{i theta}        so  (z + i rho)^p = r^p (cos p theta, sin p theta)
//   (x + i y) / rho = e^{i phi}      so  ((x + i y) / rho)^p = (cos p phi, sin p phi)
// and Eq. 2.3's r^p (sin p theta cos p phi, sin p theta sin p phi, cos p theta) follows from
// complex products alone. On the polar axis (rho = 0) phi = 0, as in the
// trig path. Only +, *, /, sqrt and inversesqrt: it runs in double as it is (real: precision.glsl).
// Requires: POWER_INTEGER (2..16), precision.glsl.

real2 complexMul(real2 a, real2 b) {
    return real2(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

#ifndef BULB_POWER_BITS
#define BULB_POWER_BITS
const int POWER_LOWEST_BIT = POWER_INTEGER & -POWER_INTEGER;
#define POWER_TAKE(bit, result, a, times) \
    if ((POWER_INTEGER & (bit)) != 0) result = (bit) == POWER_LOWEST_BIT ? (a) : times(result, a)
#define POWER_SQUARE(bit, a, times) if (POWER_INTEGER >= (bit)) a = times(a, a)

#define POWER_MINUS_ONE (POWER_INTEGER - 1)
const int POWER_MINUS_ONE_LOWEST_BIT = POWER_MINUS_ONE & -POWER_MINUS_ONE;
#define POWER_MINUS_ONE_TAKE(bit, result, x) \
    if ((POWER_MINUS_ONE & (bit)) != 0) result = (bit) == POWER_MINUS_ONE_LOWEST_BIT ? (x) : result * (x)
#define POWER_MINUS_ONE_SQUARE(bit, x) if (POWER_MINUS_ONE >= (bit)) x = x * x

// (x, y) / rho and rho = |(x, y)|; (1, 0) and 0 on the polar axis. In float a square root and a
// division, one special-function instruction each and correctly rounded on llvmpipe. In double,
// where each of them is a sequence of fused multiply-adds, from one inverse square root of rho^2.
vec2 unitAzimuth(vec2 xy, out float rho) {
    rho = length(xy);
    return rho > 0.0 ? xy / rho : vec2(1.0, 0.0);
}
dvec2 unitAzimuth(dvec2 xy, out double rho) {
    double rho2 = dot(xy, xy);
    double inverse = rho2 > 0.0 ? inversesqrt(rho2) : 0.0LF;
    rho = rho2 * inverse;
    return rho2 > 0.0 ? xy * inverse : dvec2(1.0, 0.0);
}
#endif

// Binary exponentiation, written out for the five bits an exponent of 2..16 has: the conditions are
// compile-time constants, so each power compiles to its squarings and products alone. (A loop
// `for (n = POWER_INTEGER; n > 0; n >>= 1)` computes the same, but the GLSL compilers tried leave it
// a loop with its branches.) The lowest set bit takes the power itself rather than 1 x it.
// a^POWER_INTEGER:
real2 complexPowInteger(real2 a) {
    real2 result = real2(1.0, 0.0);
    POWER_TAKE(1, result, a, complexMul);
    POWER_SQUARE(2, a, complexMul);  POWER_TAKE(2, result, a, complexMul);
    POWER_SQUARE(4, a, complexMul);  POWER_TAKE(4, result, a, complexMul);
    POWER_SQUARE(8, a, complexMul);  POWER_TAKE(8, result, a, complexMul);
    POWER_SQUARE(16, a, complexMul); POWER_TAKE(16, result, a, complexMul);
    return result;
}

// x^(POWER_INTEGER - 1), for the derivative's chain rule: the same bits of POWER_INTEGER - 1
real powIntegerMinusOne(real x) {
    real result = 1.0;
    POWER_MINUS_ONE_TAKE(1, result, x);
    POWER_MINUS_ONE_SQUARE(2, x);  POWER_MINUS_ONE_TAKE(2, result, x);
    POWER_MINUS_ONE_SQUARE(4, x);  POWER_MINUS_ONE_TAKE(4, result, x);
    POWER_MINUS_ONE_SQUARE(8, x);  POWER_MINUS_ONE_TAKE(8, result, x);
    return result;
}

real3 bulbPowerInteger(real3 z) {
    real rho;
    real2 unitXY = unitAzimuth(z.xy, rho);
    real2 polar = complexPowInteger(real2(z.z, rho));   // r^p (cos p theta, sin p theta)
    real2 azimuth = complexPowInteger(unitXY);          // (cos p phi, sin p phi)
    return real3(polar.y * azimuth.x, polar.y * azimuth.y, polar.x);
}
