// The fragment stage of flat and Gouraud shading: the side the pixel shows
// picks its sums, and the surface colour (per pixel, whatever the model)
// multiplies the ambient+diffuse one; the emission adds to both.
// Provides: vec3 lit_intensity(), unclamped; the entry program clamps it once.
#pragma once
#include "sides_pars.glsl"
#include "lit_pars.glsl"
#include "color_frag.glsl"
#include "emission_frag.glsl"
#include "brdf_pars.glsl"

vec3 lit_intensity() {
#if ILLUMINATION == 2 && TRANSMISSION && HAS_TRANSMISSION_MAP
    pbr_transmission = v_pbr_transmission;
#endif
#if ILLUMINATION == 2 && TRANSMISSION && HAS_THICKNESS_MAP
    pbr_thickness = v_pbr_thickness;
#endif
#if HAS_COLOR
#if TWO_SIDED
    vec3 D = gl_FrontFacing ? v_diffuse : v_diffuse_back;
    vec3 S = gl_FrontFacing ? v_specular : v_specular_back;
#else
    vec3 D = v_diffuse;
    vec3 S = v_specular;
#endif
#if ILLUMINATION == 2 && HAS_MR_MAP
    pbr_metallic = v_pbr_metallic;
#endif
#if ILLUMINATION == 2 && TWO_SIDED
    return emitted() + pbr_combine(surface_color(), D, S, gl_FrontFacing ? v_specular0 : v_specular0_back);
#elif ILLUMINATION == 2
    return emitted() + pbr_combine(surface_color(), D, S, v_specular0);
#endif
    return emitted() + colored(D, S);
#elif TWO_SIDED
    return emitted() + (gl_FrontFacing ? v_intensity : v_intensity_back);
#else
    return emitted() + v_intensity;
#endif
}
