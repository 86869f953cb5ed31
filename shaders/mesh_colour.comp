#version 430
// The artist look's surface colour at given points (app/gpu/slab_sampler.py vertex_albedo): the orbit
// trap's albedo of shaders/orbit_trap.glsl, linear, for a mesh export's vertex colours. Built with
// ORBIT_TRAP_COLOUR.

layout(local_size_x = 64) in;

#include "fractal.glsl"
#include "orbit_trap.glsl"

layout(std430, binding = 0) readonly buffer Points { vec4 points[]; };   // xyz used
layout(std430, binding = 1) writeonly buffer Albedos { vec4 albedos[]; };
uniform int uCount;

void main() {
    int i = int(gl_GlobalInvocationID.x);
    if (i < uCount) albedos[i] = vec4(orbitTrapAlbedo(points[i].xyz), 1.0);
}
