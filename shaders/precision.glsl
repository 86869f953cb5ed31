// The precision of positions, ray parameters and the DE (docs/double-precision.md).
// Default: float32. PRECISION_DOUBLE: world positions (the eye, hit points, shadow-ray origins), the
// march's ray parameter t, the DE and the normal's finite differences in double; directions,
// shading and the riding test stay float (their quantities are relative to t: float keeps them).
// Provides: real, real2, real3, FLOAT_EPSILON, REAL_EPSILON (the type's machine epsilon, for offsets
// of a few ulps), rayReal (the march's ray parameter t).

#ifndef PRECISION_GLSL
#define PRECISION_GLSL
#define FLOAT_EPSILON 1.2e-7   // float32's machine epsilon
#ifdef PRECISION_DOUBLE
#define real double
#define real2 dvec2
#define real3 dvec3
#define rayReal double
#define REAL_EPSILON 2.2e-16
#else
#define real float
#define real2 vec2
#define real3 vec3
#define rayReal float
#define REAL_EPSILON FLOAT_EPSILON
#endif
#endif
