#version 330 core
// Flat shading: the facet's intensity from its provoking vertex, clamped once.
// Reads TWO_SIDED (default 0), as flat.vert does.
#include "output.glsl"
#ifndef TWO_SIDED
#define TWO_SIDED 0
#endif

flat in vec3 v_intensity;
#if TWO_SIDED
flat in vec3 v_intensity_back;
#endif

void main() {
#if TWO_SIDED
    f_color = encode_output(gl_FrontFacing ? v_intensity : v_intensity_back);
#else
    f_color = encode_output(v_intensity);
#endif
}
