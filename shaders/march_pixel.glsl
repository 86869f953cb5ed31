// Pass 2's work for one pixel, shared by march_pass.frag and march_pass.comp: the pixel's view ray,
// from the eye (`classic`) or, with ACCELERATED, from its ring's riding distance out of pass 1
// (section 5.1; the block's primary pixel too).
// Returns (t, steps, hit, d): t = ray parameter where the march stopped (world units), d = the DE
// there (pass 3's normal reuses it as its centre tap).
// With EXHAUSTED_BEST a ray out of steps shows its best candidate (exhausted_best.glsl).
// Requires: camera.glsl, fractal.glsl, march.glsl, exhausted_best.glsl, hit_refine.glsl, and
// accel_data.glsl with ACCELERATED.

vec4 marchPixel(ivec2 pixel) {
    vec3 dir = rayDirection(imagePlane(vec2(pixel) + 0.5));
    rayReal t = 0.0;
    real d = 0.0;
    int steps = 0;
    bool hit = false;
    float tIn, tOut;
    if (boundingInterval(vec3(uEye), dir, tIn, tOut)) {
#ifdef ACCELERATED
        const int B = ACCELERATION_BLOCK_SIZE;
        ivec2 block = pixel / B;
        ivec2 offset = pixel - block * B - B / 2;
        int ring = ringOfSquaredOffset(offset.x * offset.x + offset.y * offset.y);
        // read from the buffer at the ring's index: a copy of the record indexed at run time would
        // go to local memory
        int record = block.y * uBlocksPerRow + block.x;
        t = rayAccelerators[record].ridingDistance[ring];
        steps = int(rayAccelerators[record].ridingSteps[ring]);
#ifdef EXHAUSTED_BEST
        // a ring that rode to the end of an exhausted primary ray's steps is shown where it rode to,
        // beside the primary's candidate: a march of its own from the eye runs out there too, mostly
        if (steps >= uMaxSteps && rayAccelerators[record].ridingSteps[0] == uint(EXHAUSTED_CANDIDATE_STEPS(uMaxSteps)))
            steps = EXHAUSTED_CANDIDATE_STEPS(uMaxSteps);
#endif
        if (t <= tOut)
#endif
#ifdef EXHAUSTED_BEST
        hit = marchBestCandidate(uEye, dir, tOut, uAlpha, uMaxSteps, t, steps, d);
#else
        hit = march(uEye, dir, tOut, uAlpha, uMaxSteps, t, steps, d);
#endif
#ifdef HIT_REFINE
        if (hit) refineHit(uEye, dir, uAlpha, t, d);
#endif
    }
    return vec4(float(t), float(steps), hit ? 1.0 : 0.0, float(d));
}
