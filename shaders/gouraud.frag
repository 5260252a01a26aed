#version 330 core
// Gouraud shading: the interpolated vertex intensity, clamped once.
// Reads TWO_SIDED (default 0), as gouraud.vert does.
#include "output.glsl"
#ifndef TWO_SIDED
#define TWO_SIDED 0
#endif

in vec3 v_intensity;
#if TWO_SIDED
in vec3 v_intensity_back;
#endif

void main() {
#if TWO_SIDED
    f_color = encode_output(gl_FrontFacing ? v_intensity : v_intensity_back);
#else
    f_color = encode_output(v_intensity);
#endif
}
