#version 330 core
// Which facet covers each pixel: gl_PrimitiveID + 1 (0 where none), exact as a
// float up to 2^24 facets. Drawn after buffers.vert, only when asked for: the
// tests use it to tell a facet disagreement at an edge from a shading error.
// Reads OBJECT_OFFSET (default 0): u_face_base numbers the facets of a scene of
// several objects one after another, in the order of its objects. A masked
// material's holes are discarded as in the picture (alpha_frag.glsl).
// Reads INSTANCED (default 0): gl_PrimitiveID restarts with every instance, so
// instance k's facet f is numbered k·F + f within its object (v_face_base = k·F,
// buffers.vert): an object of N instances holds N·F facets, instance by instance.
#include "color_frag.glsl"
#include "alpha_frag.glsl"
#ifndef OBJECT_OFFSET
#define OBJECT_OFFSET 0
#endif
#ifndef INSTANCED
#define INSTANCED 0
#endif
#if OBJECT_OFFSET
uniform float u_face_base;
#endif
#if INSTANCED
flat in float v_face_base;
#endif
layout(location = 0) out vec4 f_face;

void main() {
    apply_alpha();
    float face = float(gl_PrimitiveID + 1);
#if INSTANCED
    face += v_face_base;
#endif
#if OBJECT_OFFSET
    face += u_face_base;
#endif
    f_face = vec4(face, 0.0, 0.0, 0.0);
}
