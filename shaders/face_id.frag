#version 330 core
// Which facet covers each pixel: gl_PrimitiveID + 1 (0 where none), exact as a
// float up to 2^24 facets. Drawn after buffers.vert, only when asked for: the
// tests use it to tell a facet disagreement at an edge from a shading error.
// Reads OBJECT_OFFSET (default 0): u_face_base numbers the facets of a scene of
// several objects one after another, in the order of its objects. A masked
// material's holes are discarded as in the picture (alpha_frag.glsl).
#include "color_frag.glsl"
#include "alpha_frag.glsl"
#ifndef OBJECT_OFFSET
#define OBJECT_OFFSET 0
#endif
#if OBJECT_OFFSET
uniform float u_face_base;
#endif
layout(location = 0) out vec4 f_face;

void main() {
    apply_alpha();
#if OBJECT_OFFSET
    f_face = vec4(u_face_base + float(gl_PrimitiveID + 1), 0.0, 0.0, 0.0);
#else
    f_face = vec4(float(gl_PrimitiveID + 1), 0.0, 0.0, 0.0);
#endif
}
