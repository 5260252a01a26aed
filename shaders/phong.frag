#version 330 core
// Phong shading: the interpolated normal is renormalised, then lit per pixel.
// Two-sided, a back face is lit with its normal negated.
#include "illumination.glsl"
#include "output.glsl"
#include "color_frag.glsl"
#include "normal_map_frag.glsl"
#include "sides_pars.glsl"
#include "emission_pars.glsl"
#include "alpha_frag.glsl"

in vec3 v_pos;
in vec3 v_normal;

void main() {
    apply_alpha();
    vec3 N = mapped_normal(unit_normal(v_normal));
#if TWO_SIDED
    if (!gl_FrontFacing) N = -N;
#endif
#if HAS_COLOR
    vec3 D, S;
    illuminate_parts(v_pos, N, D, S);
    f_color = encode_output(emitted() + colored(D, S));
#else
    f_color = encode_output(emitted() + illuminate(v_pos, N));
#endif
}
