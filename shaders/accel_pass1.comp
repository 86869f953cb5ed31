#version 430
// Pass 1 of the accelerated method (section 5.1): one primary ray per acceleration block, through
// the block's centre pixel, marched as in `classic`; on the way, for every ring of secondary rays
// (Figure 5.2), the riding test of chapter 4 finds how far the ring's worst-placed ray may skip.
// Blocks at the right and bottom edges may reach outside the image: their centre ray is marched
// all the same (the camera formula holds for any pixel position).

layout(local_size_x = WORK_GROUP_X, local_size_y = WORK_GROUP_Y) in;

#include "camera.glsl"
#include "fractal.glsl"
#include "march.glsl"
#include "exhausted_best.glsl"
#include "riding.glsl"
#include "accel_data.glsl"
#include "de_counter.glsl"

uniform float uRidingFactor;  // the riding test trusts balls of radius uRidingFactor x DE (near field)
uniform ivec2 uBlockOrigin;  // first block of the tile being rendered
uniform ivec2 uBlockEnd;     // one past its last block

void main() {
    ivec2 block = uBlockOrigin + ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(block, uBlockEnd))) return;

    const int B = ACCELERATION_BLOCK_SIZE;
    const int H = B / 2;
    vec2 centrePixel = vec2(block * B + H) + 0.5;
    vec2 centrePlane = imagePlane(centrePixel);
    vec3 dir = rayDirection(centrePlane);

    // worst-placed (largest-angle) ray of each ring, over the whole block
    float sinTheta[ACCELERATION_RAY_COUNT];
    for (int q = 0; q < ACCELERATION_RAY_COUNT; q++) sinTheta[q] = 0.0;
    for (int dy = -H; dy <= H; dy++) {
        for (int dx = -H; dx <= H; dx++) {
            int q = ringOfSquaredOffset(dx * dx + dy * dy);
            vec2 delta = imagePlane(centrePixel + vec2(dx, dy)) - centrePlane;
            sinTheta[q] = max(sinTheta[q], sinThetaBetween(centrePlane, delta));
        }
    }
    float cosTheta[ACCELERATION_RAY_COUNT];
    for (int q = 0; q < ACCELERATION_RAY_COUNT; q++) {
        sinTheta[q] = min(sinTheta[q] * RIDING_THETA_SAFETY, 1.0);
        cosTheta[q] = sqrt(1.0 - sinTheta[q] * sinTheta[q]);
    }

    RayAccelerationData rec;
    bool riding[ACCELERATION_RAY_COUNT];
    for (int q = 0; q < ACCELERATION_RAY_COUNT; q++) {
        rec.ridingDistance[q] = 0.0;
        rec.ridingSteps[q] = 0u;
        riding[q] = true;
    }

    float tIn, tOut;
    // the rings ride only inside the ball of the hit region, also where DISABLE_BOUNDING_SKIP
    // marches on beyond it: so that the skip leaves the riding distances, and the image, as they are
    float tInRide, tOutRide;
    bool ridable = ballInterval(vec3(uEye), dir, hitRegionRadius(vec3(uEye), uAlpha), tInRide, tOutRide);
    if (boundingInterval(vec3(uEye), dir, tIn, tOut)) {
        // the march in real (double with PRECISION_DOUBLE); the riding test in float, which its
        // quantities (t and DE along one ray, all relative to t) need no more than
        rayReal t = 0.0;
        float tPrev = 0.0, rRidePrev = 0.0;
        int steps = 0;
        bool stopped = false;   // hit, or left the hit region: not out of steps
#ifdef EXHAUSTED_BEST
        float bestT = -1.0, bestRatio = 3.0e38;   // as exhausted_best.glsl, for ring 0
#endif
        while (steps < uMaxSteps) {
            real rReal = DE(uEye + t * dir);
            float r = float(rReal);
            steps++;
            // ring 0 (the primary ray): the state before this evaluation, so that pass 2
            // repeats it and ends exactly where `classic` ends
            rec.ridingDistance[0] = float(t);
            rec.ridingSteps[0] = uint(steps - 1);
            // inside the set (DE <= 0) there is no ball to ride in: the other rings keep what
            // they have (farExit would square a negative radius into a positive one)
            if (r <= 0.0) { stopped = true; break; }
            // Listing 2.1's estimate may over-estimate near the set, so its balls are shrunk; in the
            // far field the DE is the exact bound |p| - R and its ball is trusted whole. (Shrinking
            // it too broke the chain of balls: from the eye of the front view the DE drops from 2.0
            // to ~0.1 in one step, and balls of 0.8 x 2.0 and 0.8 x 0.1 spaced 2.0 apart never meet.)
            float rRide = inFarField(uEye + t * dir) ? r : r * uRidingFactor;
            for (int q = 1; q < ACCELERATION_RAY_COUNT; q++) {
                if (!riding[q] || !ridable || t > tOutRide) continue;
                if (steps > 1 && !neckPasses(tPrev, rRidePrev, float(t), rRide, sinTheta[q], cosTheta[q])) {
                    riding[q] = false;
                    continue;
                }
                float s = farExit(float(t), rRide, sinTheta[q], cosTheta[q]);
                if (s > rec.ridingDistance[q]) {
                    rec.ridingDistance[q] = s;
                    rec.ridingSteps[q] = uint(steps);
                }
            }
            if (isHit(rReal, uAlpha, t)) { stopped = true; break; }
#ifdef EXHAUSTED_BEST
            if (t > 0.0 && t <= tOutRide && r < bestRatio * float(t)) { bestRatio = r / float(t); bestT = float(t); }
#endif
            tPrev = float(t);
            rRidePrev = rRide;
            t += rayReal(rReal);
            if (t > tOut) { stopped = true; break; }
        }
#ifdef EXHAUSTED_BEST
        // out of steps inside the hit region: ring 0 resumes at the best candidate, marked by its
        // step count, and pass 2 shows it there (marchBestCandidate), where `classic` shows the
        // same candidate of the same march
        if (!stopped && bestT >= 0.0 && ridable && t <= tOutRide) {
            rec.ridingDistance[0] = bestT;
            rec.ridingSteps[0] = uint(EXHAUSTED_CANDIDATE_STEPS(uMaxSteps));
        }
#endif
    }
    rayAccelerators[block.y * uBlocksPerRow + block.x] = rec;
    countDEEvaluations(block.y * uBlocksPerRow + block.x);
}
