// MARCH_COVER, the sphere-tracing loop's hook for the shadow groups (shaders/shadow_groups.comp,
// docs/rendering/shadows.md "Shared shadow rays"): a ray marched on behalf of nearby rays, whose points at
// parameter u lie within delta(u) = h.coverOffset + h.coverTurn u of its own point at u.
//
// At an evaluated point x(t) with DE d, the DE at a nearby ray's point y(u) is at least
// d - delta(u) - |u - t| (the DE is 1-Lipschitz and |y(u) - x(t)| <= |y(u) - x(u)| + |u - t|). So no
// point of [t - r, t + r] of a nearby ray passes the hit test DE < alpha u where
// d - delta(t + r) - r >= alpha (t + r), with delta(t) = offset + turn t:
//     r = (d - delta(t) - alpha t) / (1 + alpha + turn),
// the ball's interval, clear for every nearby ray. Overlapping intervals merge into a part; a nearby
// ray's march (MARCH_SKIPS) jumps over it. A part keeps its smallest (d - delta) / t, the darkest
// penumbra term a nearby ray can have at its balls (soft shadows).
// Soft shadows: where a ball's term may be the darkest (k (d - delta) < t) and is known only to more
// than PENUMBRA_TOLERANCE (k delta > tolerance t), the nearby rays must evaluate their own DE there,
// so every part ends at t and none starts before it.
// Up to MARCH_PARTS parts are kept in h.skipStart/skipStop/skipRatio; a part that finds no free slot
// takes the one of fewest balls, if it has more.

// a penumbra term known to within this is good enough: 1/255 of the light after soft_shadow.glsl's
// smoothstep (slope at most 1.5)
#define PENUMBRA_TOLERANCE (1.0 / (255.0 * 1.5))

void storeCoverPart(inout MarchHooks h) {
    if (h.part.w == 0.0) return;
    int slot = -1;
    float fewest = h.part.w;
    for (int i = 0; i < MARCH_PARTS; i++) {
        if (h.coverBalls[i] < fewest) {
            fewest = h.coverBalls[i];
            slot = i;
        }
    }
    for (int i = 0; i < MARCH_PARTS; i++) {   // a constant index each: the vectors stay in registers
        if (i == slot) {
            h.skipStart[i] = h.part.x;
            h.skipStop[i] = h.part.y;
            h.skipRatio[i] = h.part.z;
            h.coverBalls[i] = h.part.w;
        }
    }
    h.part = vec4(0.0);
}

void coverBall(inout MarchHooks h, float t, float d, float alpha, bool soft) {
    float delta = h.coverOffset + h.coverTurn * t;
    if (soft && h.penumbraK * (d - delta) < t && h.penumbraK * delta > PENUMBRA_TOLERANCE * t) {
        h.part.y = min(h.part.y, t);
        if (h.part.y > h.part.x) storeCoverPart(h); else h.part = vec4(0.0);
        for (int i = 0; i < MARCH_PARTS; i++) {
            if (h.skipStart[i] < t) h.skipStop[i] = min(h.skipStop[i], t);
        }
        h.coverFloor = t;
        return;
    }
    float r = (d - delta - alpha * t) / (1.0 + alpha + h.coverTurn);
    float start = max(t - r, h.coverFloor), stop = t + r;
    if (!(stop > start)) return;
    float ratio = (d - delta) / max(t, 1e-6);
    if (h.part.w > 0.0 && start <= h.part.y) {
        h.part = vec4(min(h.part.x, start), max(h.part.y, stop), min(h.part.z, ratio), h.part.w + 1.0);
    } else {
        storeCoverPart(h);
        h.part = vec4(start, stop, ratio, 1.0);
    }
}
