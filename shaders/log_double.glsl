// Natural logarithm in double (GLSL has none): x = m 2^e with m in [sqrt(1/2), sqrt(2)), then
// log x = e ln 2 + 2 atanh(s), s = (m - 1) / (m + 1), |s| <= 0.172, by its odd series to s^21
// (truncation below 0.0295^11 ~ 1e-17 relative). +, *, one / and frexp only.
// Why: the DE's 0.5 log(r) r / dr at an orbit that did not escape has r = |z_n| near 1, where
// log(r) ~ r - 1 is tiny; float's log of float(r) loses r - 1 to the rounding of r (relative DE
// errors of 1e-3 and more, measured on llvmpipe 1e-11 from the surface; docs/double-precision.md).

double logDouble(double x) {
    int e;
    double m = frexp(x, e);                         // x = m 2^e, m in [0.5, 1)
    if (m < 0.70710678118654752lf) { m *= 2.0lf; e -= 1; }
    double s = (m - 1.0lf) / (m + 1.0lf);
    double s2 = s * s;
    // Horner's scheme over 1/21, 1/19, ... 1/1, the coefficients written as the doubles nearest them:
    // a double division is a sequence of fused multiply-adds on a GPU, too dear to repeat per term
    double series = 0.047619047619047616lf;
    series = series * s2 + 0.05263157894736842lf;
    series = series * s2 + 0.058823529411764705lf;
    series = series * s2 + 0.06666666666666667lf;
    series = series * s2 + 0.07692307692307693lf;
    series = series * s2 + 0.09090909090909091lf;
    series = series * s2 + 0.1111111111111111lf;
    series = series * s2 + 0.14285714285714285lf;
    series = series * s2 + 0.2lf;
    series = series * s2 + 0.3333333333333333lf;
    series = series * s2 + 1.0lf;
    return double(e) * 0.69314718055994530942lf + 2.0lf * s * series;
}
