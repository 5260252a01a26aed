#version 330 core
// Phong shading: the interpolated normal is renormalised, then lit per pixel.
// Reads TWO_SIDED (default 0): a back face is lit with its normal negated.
#include "illumination.glsl"
#include "output.glsl"
#include "color_frag.glsl"
#ifndef TWO_SIDED
#define TWO_SIDED 0
#endif

in vec3 v_pos;
in vec3 v_normal;

void main() {
    // Opposite vertex normals can interpolate to zero; keep any unit vector then.
    float len = length(v_normal);
    vec3 N = len > 0.0 ? v_normal / len : vec3(0.0, 0.0, 1.0);
#if TWO_SIDED
    if (!gl_FrontFacing) N = -N;
#endif
#if HAS_COLOR
    vec3 D, S;
    illuminate_parts(v_pos, N, D, S);
    f_color = encode_output(surface_color() * D + S);
#else
    f_color = encode_output(illuminate(v_pos, N));
#endif
}
