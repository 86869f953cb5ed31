// The precision of positions, ray parameters and the DE (docs/double-precision.md).
// Default: float32. PRECISION_DOUBLE: world positions (the eye, hit points, shadow-ray origins), the
// march's ray parameter t, the DE and the normal's finite differences in double; directions,
// shading and the riding test stay float (their quantities are relative to t: float keeps them).
// Provides: real, real2, real3, FLOAT_EPSILON, REAL_EPSILON (the type's machine epsilon, for offsets of a few ulps),
// rayReal (the march's ray parameter t), NORMAL_EPSILON (the normal offset's floor, in ulps),
// SHADOW_ORIGIN(p) (a shadow ray's origin).
// Measurement builds only (bench/double_choices.py): each of FLOAT_RAY_PARAMETER, FLOAT_LOG,
// FLOAT_NORMAL_OFFSET, FLOAT_SHADOW_ORIGIN puts one step of the double build back into float.

#ifndef PRECISION_GLSL
#define PRECISION_GLSL
#define FLOAT_EPSILON 1.2e-7   // float32's machine epsilon
#ifdef PRECISION_DOUBLE
#define real double
#define real2 dvec2
#define real3 dvec3
#define REAL_EPSILON 2.2e-16
#else
#define real float
#define real2 vec2
#define real3 vec3
#define REAL_EPSILON FLOAT_EPSILON
#endif

#if defined(PRECISION_DOUBLE) && !defined(FLOAT_RAY_PARAMETER)
#define rayReal double
#else
#define rayReal float
#endif
#ifdef FLOAT_NORMAL_OFFSET
#define NORMAL_EPSILON FLOAT_EPSILON
#else
#define NORMAL_EPSILON REAL_EPSILON
#endif
#ifdef FLOAT_SHADOW_ORIGIN
#define SHADOW_ORIGIN(p) real3(vec3(p))
#else
#define SHADOW_ORIGIN(p) (p)
#endif
#endif
