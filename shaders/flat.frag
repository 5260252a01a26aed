#version 330 core
// Flat shading: the facet's intensity from its provoking vertex, clamped once;
// with a surface colour, C (per pixel) times the facet's ambient+diffuse sum,
// plus its specular sum. Reads TWO_SIDED (default 0), as flat.vert does.
#include "output.glsl"
#include "color_frag.glsl"
#ifndef TWO_SIDED
#define TWO_SIDED 0
#endif

#if HAS_COLOR
flat in vec3 v_diffuse;
flat in vec3 v_specular;
#if TWO_SIDED
flat in vec3 v_diffuse_back;
flat in vec3 v_specular_back;
#endif
#else
flat in vec3 v_intensity;
#if TWO_SIDED
flat in vec3 v_intensity_back;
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
