// HIT_SETTLE: where a view ray hit, the point it shades is where the ray crosses into the hit shell,
// g(t) = DE(t) - alpha t = 0 (Eq. 5.4's test with equality), found between the march's last two
// points: the last one outside the shell (g >= 0) and the hit (g < 0). The march's hit lies anywhere
// in the shell, and where depends on where the march began (accel's pixels begin at their ring's
// riding distance, classic's at the eye); the crossing is a function of the ray alone, so both shade
// the same point. HIT_SETTLE_STEPS regula-falsi steps (Illinois: a side kept twice has its g halved),
// one DE evaluation each; the last point evaluated is the one shaded (its DE is pass 3's centre tap).
// A hit with no bracket (its march's first evaluation hit) is left where it is.
// Requires: fractal.glsl, march.glsl. Origin and d are real, t rayReal (precision.glsl), as in march().

// 1: at 320 x 320 (front, broccolis, cave) 2 and 3 steps moved accel-vs-classic FLIP by under 0.001
const int HIT_SETTLE_STEPS = 1;

// t0, d0: the last evaluated point outside the shell (t0 < 0: none); t, d: the hit on entry, the
// settled point on return.
// Returns the part of the last step not taken, 1 - (t_settled - t0) / (t_hit - t0): the continuous step
// count is the march's less it (0 where there is no bracket).
float settleHit(real3 origin, vec3 dir, float alpha, rayReal t0, real d0, inout rayReal t, inout real d) {
    if (t0 < 0.0) return 0.0;
    rayReal tHit = t;
    real dHit = d;
    rayReal a = t0, b = t;
    real ga = d0 - real(alpha) * real(t0), gb = d - real(alpha) * real(t);
    int side = 0;
    for (int i = 0; i < HIT_SETTLE_STEPS; i++) {
        rayReal c = b - rayReal(gb) * (b - a) / rayReal(gb - ga);
        real dc = DE(origin + c * dir);
        real gc = dc - real(alpha) * real(c);
        t = c;
        d = dc;
        if (gc < 0.0) {
            b = c; gb = gc;
            if (side == -1) ga *= 0.5;
            side = -1;
        } else {
            a = c; ga = gc;
            if (side == 1) gb *= 0.5;
            side = 1;
        }
    }
    return 1.0 - stepFraction(float((t - t0) / (tHit - t0)), float(dHit / d0) - 1.0);
}
