#version 430
// Pass 2 in compute with refill: the march of march_pixel.glsl (the plain step rule, with or
// without EXHAUSTED_BEST), but a lane whose ray has ended takes the next ray of its work group at
// once, so that a warp's lanes keep evaluating DEs while its slowest ray marches on: a warp runs
// in lockstep, and with one ray per lane each waits for the longest of its 32 rays
// (bench/lockstep_counts.py). Work group g owns rays [g uRaysPerGroup, (g + 1) uRaysPerGroup) of
// the tile, handed out by a shared counter; ray i is pixel i % 32 of the i / 32-th 8 x 4 block of
// the tile in row order, so a warp starts on neighbouring pixels. Every ray takes the same steps,
// in the same order, as in march_pass.comp: the image is the same.
// Not for HIT_REFINE or MARCH_RELAXATION (app/gpu/pass_programs.py keeps march_pass.comp then).
#if defined(HIT_REFINE) || defined(MARCH_RELAXATION)
#error march_refill.comp has the plain step rule and no hit refinement: use march_pass.comp
#endif

#include "camera.glsl"
#include "fractal.glsl"
#include "march.glsl"
#include "exhausted_best.glsl"
#include "de_counter.glsl"
#ifdef ACCELERATED
#include "accel_data.glsl"
#endif

layout(local_size_x = 64) in;
layout(rgba32f, binding = 0) uniform writeonly image2D uMarchImage;

uniform ivec2 uTileOrigin;      // first pixel of the tile
uniform ivec2 uTileEnd;         // one past its last pixel
uniform uint  uRaysPerGroup;    // rays each work group marches

shared uint sNextRay;           // the next of the work group's rays to hand out

// This lane's ray: its pixel and march state (march(): origin uEye, t and steps so far, tEnd).
ivec2 pixel;
vec3 dir;
rayReal t;
int steps;
float tEnd;
bool candidateOnly;             // pass 1's exhausted candidate: one evaluation, then shown
#ifdef EXHAUSTED_BEST
float tRegionEnd;               // marchBestCandidate's: candidates and running out count only before it
rayReal bestT;
real bestD;
float bestRatio;
#endif
#ifdef COUNT_DE_EVALUATIONS
uint evaluations0, iterations0; // the counters when this ray started
#endif

int tileRays() {
    ivec2 size = uTileEnd - uTileOrigin;
    return ((size.x + 7) / 8) * ((size.y + 3) / 4) * 32;
}

ivec2 pixelOfRay(int i) {
    int blocksPerRow = (uTileEnd.x - uTileOrigin.x + 7) / 8;
    int block = i / 32, lane = i % 32;
    return uTileOrigin + ivec2((block % blocksPerRow) * 8 + lane % 8, (block / blocksPerRow) * 4 + lane / 8);
}

void storeRay(bool hit, real d) {
    imageStore(uMarchImage, texelOfPixel(pixel), vec4(float(t), float(steps), hit ? 1.0 : 0.0, float(d)));
#ifdef COUNT_DE_EVALUATIONS
    int slot = 2 * (pixel.y * uImageSize.x + pixel.x);
    deEvaluations[slot] = gDEEvaluations - evaluations0;
    deEvaluations[slot + 1] = gDEIterations - iterations0;
#endif
}

// Sets up ray i as march_pixel.glsl does: true if it needs DE evaluations; a ray that needs none
// (outside the tile, missing the bounding ball, beyond it from pass 1, or out of steps there) is
// stored at once.
bool startRay(int i) {
    pixel = pixelOfRay(i);
    if (any(greaterThanEqual(pixel, uTileEnd))) return false;
#ifdef COUNT_DE_EVALUATIONS
    evaluations0 = gDEEvaluations;
    iterations0 = gDEIterations;
#endif
    dir = rayDirection(imagePlane(vec2(pixel) + 0.5));
    t = 0.0;
    steps = 0;
    candidateOnly = false;
    float tIn;
    if (!boundingInterval(vec3(uEye), dir, tIn, tEnd)) { storeRay(false, 0.0); return false; }
#ifdef ACCELERATED
    const int B = ACCELERATION_BLOCK_SIZE;
    ivec2 block = pixel / B;
    ivec2 offset = pixel - block * B - B / 2;
    int ring = RING_OF_SQUARED_OFFSET[offset.x * offset.x + offset.y * offset.y];
    RayAccelerationData rec = rayAccelerators[block.y * uBlocksPerRow + block.x];
    t = rec.ridingDistance[ring];
    steps = int(rec.ridingSteps[ring]);
#ifdef EXHAUSTED_BEST
    if (steps >= uMaxSteps && rec.ridingSteps[0] == uint(EXHAUSTED_CANDIDATE_STEPS(uMaxSteps)))
        steps = EXHAUSTED_CANDIDATE_STEPS(uMaxSteps);
#endif
    if (!(t <= tEnd)) { storeRay(false, 0.0); return false; }
#endif
#ifdef EXHAUSTED_BEST
    if (steps == EXHAUSTED_CANDIDATE_STEPS(uMaxSteps)) {
        candidateOnly = true;
        return true;
    }
    vec3 o = vec3(uEye);
    float tRegionIn;
    if (!ballInterval(o, dir, hitRegionRadius(o, uAlpha), tRegionIn, tRegionEnd)) tRegionEnd = -1.0;
    bestT = -1.0;
    bestD = 0.0;
    bestRatio = 3.0e38;
#endif
    if (steps >= uMaxSteps) { storeRay(false, 0.0); return false; }
    return true;
}

void main() {
    if (gl_LocalInvocationIndex == 0u) sNextRay = gl_WorkGroupSize.x;
    memoryBarrierShared();
    barrier();
    int base = int(gl_WorkGroupID.x * uRaysPerGroup);
    int end = min(base + int(uRaysPerGroup), tileRays());
    int i = base + int(gl_LocalInvocationIndex);
    bool marching = false;
    while (i < end && !(marching = startRay(i))) i = base + int(atomicAdd(sNextRay, 1u));
    while (marching) {
        // one step of march() / marchBestCandidate() for every lane that has a ray
        real d = DE(uEye + t * dir);
        bool done = false, hit = false;
        if (candidateOnly) {
            steps = uMaxSteps;
            done = hit = true;
        } else {
            steps++;
            if (d < uAlpha * t) {
                done = hit = true;
            } else {
#ifdef EXHAUSTED_BEST
                if (t > 0.0 && t <= tRegionEnd && d < bestRatio * t) {
                    bestRatio = float(d / t);
                    bestT = t;
                    bestD = d;
                }
#endif
                t += rayReal(d);
                if (t > tEnd) {
                    done = true;
                } else if (steps >= uMaxSteps) {
                    done = true;
#ifdef EXHAUSTED_BEST
                    if (!(bestT < 0.0 || t > tRegionEnd)) {
                        t = bestT;
                        d = bestD;
                        hit = true;
                    }
#endif
                }
            }
        }
        if (done) {
            storeRay(hit, d);
            marching = false;
            i = base + int(atomicAdd(sNextRay, 1u));
            while (i < end && !(marching = startRay(i))) i = base + int(atomicAdd(sNextRay, 1u));
        }
    }
}
