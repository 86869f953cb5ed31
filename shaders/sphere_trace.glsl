// The sphere-tracing loop (Hart 1996; thesis section 2.2) with Eq. 5.4's stop criterion, written once.
// Every march of a ray is this loop: pass 2's view rays (march_pixel.glsl) with the best candidate of a
// ray out of steps (exhausted_best.glsl) and the hit refinement (hit_refine.glsl), and pass 3's shadow
// rays, hard (shade.glsl; shadow_march.glsl adds the double build's float tail) and soft
// (soft_shadow.glsl). Pass 1's block march (accel_pass1.comp) interleaves the riding test with its
// steps and the shadow bundles (shadow_bundle.comp) march bundle steps along an axis: both are loops of
// their own, with the same hit test, isHit (march.glsl).
//
// The variants are hooks, on where their bit is set in `hooks` (march.glsl declares the bits and the
// state, MarchHooks):
//   MARCH_CANDIDATE  every evaluated point that is no hit goes to keepCandidate: h keeps the point of
//                    smallest DE / t in (0, h.candidateEnd] (the caller shows it where the steps ran out)
//   MARCH_PENUMBRA   h.penumbra keeps the smallest k DE / t over those points (Quilez's soft shadow)
//   MARCH_SKIPS      a step that lands in a part known clear, [h.skipStart[i], h.skipStop[i]), jumps to
//                    its end without spending a step there, and with MARCH_PENUMBRA takes that part's
//                    smallest DE / t (h.skipRatio[i]) into the penumbra
//   MARCH_COVER      every evaluated point that is no hit goes to coverBall (march_cover.glsl): its DE
//                    ball, shrunk for rays within h.coverOffset + h.coverTurn t, joins the parts
//                    of those rays it proves clear (the shadow groups' leader ray)
// Why a bit mask and a struct: the hooks' state outlives the loop (the caller takes the candidate or
// the penumbra from it), so the loop updates a struct it is given; the mask is a constant at each call
// site, and GLSL compilers inline every function, so a hook that is off folds away as if the loop had
// been written without it, with no #define and no copy per variant. Macro hooks would need one
// instantiation of this file per variant; this way there is one per precision.
//
// The contract, the plain march's: from parameter t, with `steps` DE evaluations already spent, march
// until a hit (true; t and d are the hit's), t > tEnd (false, with t past tEnd: a caller that marches on
// from tEnd relies on it), or maxSteps evaluations (false, t where the steps ran out, not past tEnd).
//
// GLSL has no templates: march.glsl includes this file once per precision a march runs in, with
// TRACE_FUNCTION (the name), TRACE_ORIGIN, TRACE_T and TRACE_D (the types of the origin, of t and of
// the DE) and TRACE_DE(p) (the DE at p, of type TRACE_D); it #undefs them at the end.

bool TRACE_FUNCTION(TRACE_ORIGIN origin, vec3 dir, float tEnd, float alpha, int maxSteps, int hooks,
                    inout MarchHooks h, inout TRACE_T t, inout int steps, out TRACE_D d) {
    d = TRACE_D(0.0);
    while (steps < maxSteps) {
        d = TRACE_DE(origin + t * dir);
        steps++;
        if (isHit(d, alpha, t)) return true;
        if ((hooks & MARCH_CANDIDATE) != 0) keepCandidate(h, t, d);
        if ((hooks & MARCH_PENUMBRA) != 0) h.penumbra = min(h.penumbra, h.penumbraK * float(d) / max(float(t), 1e-6));
        if ((hooks & MARCH_COVER) != 0) coverBall(h, float(t), float(d), alpha, (hooks & MARCH_PENUMBRA) != 0);
        t += TRACE_T(d);
        if ((hooks & MARCH_SKIPS) != 0) {
            for (int i = 0; i < MARCH_PARTS; i++) {
                if (t >= h.skipStart[i] && t < h.skipStop[i]) {
                    t = TRACE_T(h.skipStop[i]);
                    if ((hooks & MARCH_PENUMBRA) != 0) h.penumbra = min(h.penumbra, h.penumbraK * h.skipRatio[i]);
                }
            }
        }
        if (t > tEnd) return false;
    }
    return false;
}

#undef TRACE_FUNCTION
#undef TRACE_ORIGIN
#undef TRACE_T
#undef TRACE_D
#undef TRACE_DE
