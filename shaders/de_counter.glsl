// Benchmark builds (COUNT_DE_EVALUATIONS) add each invocation's DE evaluations to one counter,
// so that a change can be judged by work done, without a GPU clock. Otherwise a no-op.
// Requires: de.glsl included before.

#ifdef COUNT_DE_EVALUATIONS
layout(std430, binding = 1) buffer DECounter { uint totalDEEvaluations; };
void countDEEvaluations() { atomicAdd(totalDEEvaluations, gDEEvaluations); }
#else
void countDEEvaluations() {}
#endif
