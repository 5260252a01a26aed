#version 330 core
// Phong shading: the interpolated normal is renormalised, then lit per pixel
// (surface_frag.glsl). Its other passes have entry programs of their own,
// on the same vertex stage: probe.frag and shadow_mask.frag.
#define SHADOW_COORDS_READ 1
#include "illumination_pars.glsl"
#include "output_frag.glsl"
#include "color_frag.glsl"
#include "surface_frag.glsl"
#include "emission_frag.glsl"
#include "alpha_frag.glsl"
#include "material_maps_pars.glsl"
#include "transmission_frag.glsl"

void main() {
    apply_alpha();
    vec3 N = shading_normal();
#if MATERIAL_MAPS
    READ_MATERIAL_MAPS(v_uv, v_uv2);  // per pixel: the material at the fragment's own texel
#endif
#if HAS_COLOR
    vec3 D, S;
    illuminate_parts(v_pos, N, D, S);
#if ILLUMINATION == 2
    f_color = encode_output(emitted() + pbr_combine(surface_color(), D, S, pbr_B));
#else
    f_color = encode_output(emitted() + colored(D, S));
#endif
#else
    f_color = encode_output(emitted() + illuminate(v_pos, N));
#endif
#if TRANSMISSION && ILLUMINATION == 2
    f_color = transmit(f_color);
#endif
}
