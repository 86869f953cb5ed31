// RayAccelerationData (Listing 5.1), one record per acceleration block, written by pass 1 and
// read by pass 2. Ring indices follow Figure 5.2. std430; app/gpu/renderer.py's numpy dtype
// accel_dtype(block) must match it (tests/gpu/test_accel_layout.py checks it on the GL driver).
// Requires: ACCELERATION_BLOCK_SIZE (3 or 5).

#if ACCELERATION_BLOCK_SIZE == 3
#define ACCELERATION_RAY_COUNT 3
#elif ACCELERATION_BLOCK_SIZE == 5
#define ACCELERATION_RAY_COUNT 6
#else
#error ACCELERATION_BLOCK_SIZE must be 3 or 5
#endif

struct RayAccelerationData {
    float ridingDistance[ACCELERATION_RAY_COUNT];  // ray parameter where marching resumes (world units)
    uint  ridingSteps[ACCELERATION_RAY_COUNT];     // DE evaluations already spent by then
};

layout(std430, binding = 0) buffer RayAccelerators {
    RayAccelerationData rayAccelerators[];
};

uniform int uBlocksPerRow;   // ceil(image width / ACCELERATION_BLOCK_SIZE)

// Figure 5.2: ring index by squared offset dx^2 + dy^2 from the block's centre (0, 1, 2, 4, 5 or 8).
// Selects, not a constant array: pass 2 indexes by each pixel's offset, and an array indexed at run
// time goes to local memory.
int ringOfSquaredOffset(int q) { return q < 3 ? q : (q == 4 ? 3 : (q == 5 ? 4 : 5)); }
