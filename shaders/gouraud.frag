#version 330 core
// Gouraud shading: the interpolated vertex intensity, clamped once; with a
// surface colour, C times the interpolated ambient+diffuse sum, plus the
// interpolated specular sum. Reads TWO_SIDED (default 0), as gouraud.vert does.
#include "output.glsl"
#include "color_frag.glsl"
#ifndef TWO_SIDED
#define TWO_SIDED 0
#endif

#if HAS_COLOR
in vec3 v_diffuse;
in vec3 v_specular;
#if TWO_SIDED
in vec3 v_diffuse_back;
in vec3 v_specular_back;
#endif
#else
in vec3 v_intensity;
#if TWO_SIDED
in vec3 v_intensity_back;
#endif
#endif

void main() {
#if HAS_COLOR
#if TWO_SIDED
    vec3 D = gl_FrontFacing ? v_diffuse : v_diffuse_back;
    vec3 S = gl_FrontFacing ? v_specular : v_specular_back;
#else
    vec3 D = v_diffuse;
    vec3 S = v_specular;
#endif
    f_color = encode_output(surface_color() * D + S);
#elif TWO_SIDED
    f_color = encode_output(gl_FrontFacing ? v_intensity : v_intensity_back);
#else
    f_color = encode_output(v_intensity);
#endif
}
