// The Mandelbulb's DE in the precision `real` names (precision.glsl), included by
// fractals/mandelbulb.glsl once as DE and, in double builds with SHADOW_FLOAT_TAIL, once more in
// float as DEFloat.
// Requires: fractals/mandelbulb.glsl's declarations, bulb_power.glsl for POWER_INTEGER, inFarField,
// logReal.

real DE(real3 pos) {
#ifdef COUNT_DE_EVALUATIONS
    gDEEvaluations++;
#endif
    real rPos = length(pos);
    if (inFarField(pos)) return rPos - uBoundRadius;

    real3 z = pos;
    real dr = 1.0;
    real r = 0.0;
    bool escaped = false;
    for (int i = 0; i < bulbIterations; i++) {
        real r2 = dot(z.xy, z.xy) + z.z * z.z;   // x^2 + y^2 as the power map takes it
        r = radiusFromSquare(r2);
        if (r > uEscapeRadius) { escaped = true; break; }
#ifdef COUNT_DE_EVALUATIONS
        gDEIterations++;
#endif
#ifdef POWER_INTEGER
        dr = min(radiusPowerMinusOne(r, r2) * bulbPower * dr + 1.0, real(1e30));   // stays finite: no 0 * inf
        z = bulbPowerInteger(z) + pos;
#else
        // polar coordinates; acos's argument clamped (rounding), theta = 0 at r = 0 (origin),
        // phi = 0 on the polar axis where atan(0, 0) is undefined
        float theta = r > 0.0 ? acos(clamp(z.z / r, -1.0, 1.0)) : 0.0;
        float phi = (z.x == 0.0 && z.y == 0.0) ? 0.0 : atan(z.y, z.x);
        dr = min(pow(r, bulbPower - 1.0) * bulbPower * dr + 1.0, 1e30);   // stays finite: no 0 * inf
        float zr = pow(r, bulbPower);
        theta *= bulbPower;
        phi *= bulbPower;
        z = zr * vec3(sin(theta) * cos(phi), sin(phi) * sin(theta), cos(theta)) + pos;
#endif
    }
    // An orbit that never escaped: Listing 2.1 would pair |z| from the top of the last pass with
    // the dr of its end, an estimate too small by about p r^(p-1) (with one iteration it is tiny
    // everywhere inside the bailout ball); |z| and dr of the same iterate belong together.
    if (!escaped) r = radiusFromSquare(dot(z, z));
    // r = 0 only at the origin's orbit (inside the set): a tiny r makes the DE strictly negative,
    // so the hit test DE < alpha * t holds even at t = 0 (an exact 0 would never stop the ray)
    r = max(r, real(1e-30));
    return 0.5 * logReal(r) * r / dr;
}
