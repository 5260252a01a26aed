#version 330 core
// Phong shading: the interpolated normal is renormalised, then lit per pixel.
// Two-sided, a back face is lit with its normal negated.
#define SHADOW_COORDS_READ 1
#include "illumination.glsl"
#include "output.glsl"
#include "color_frag.glsl"
#include "normal_map_frag.glsl"
#include "sides_pars.glsl"
#include "emission_pars.glsl"
#include "alpha_frag.glsl"

in vec3 v_pos;
in vec3 v_normal;

// PROBE_INPUTS (default 0): the pixel inspector's pass writes what the pictures gave this fragment, filtered
// as the GL filters them (mipmaps, anisotropy), which no host twin can reproduce exactly: 0 the surface
// colour C, 1 the emission E, 2 the normal as the normal map bent it (before the two-sided turn).
#ifndef PROBE_INPUTS
#define PROBE_INPUTS 0
#endif
#if PROBE_INPUTS
uniform int u_probe;
#endif

void main() {
    apply_alpha();
#if SHADOW_MASK
    {
        vec3 Nm = mapped_normal(unit_normal(v_normal));
#if TWO_SIDED
        if (!gl_FrontFacing) Nm = -Nm;
#endif
        f_color = vec4(shadow_code(v_pos, Nm), 0.0, 0.0, 1.0);
        return;
    }
#endif
#if PROBE_INPUTS
    vec3 given = u_probe == 0 ? surface_color() : (u_probe == 1 ? emitted() : mapped_normal(unit_normal(v_normal)));
    f_color = vec4(given, 1.0);
    return;
#endif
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
