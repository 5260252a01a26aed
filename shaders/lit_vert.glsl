// The vertex stage of flat and Gouraud shading: the illumination evaluated at
// one point with one normal, handed on unclamped (only the pixel is clamped).
// Two-sided, the point is also lit with the normal negated, for the back faces.
// Provides: void light_vertex(vec3 P, vec3 N), P relative to the scene's centre.
#pragma once
#include "illumination_pars.glsl"
#include "lit_pars.glsl"

void light_vertex(vec3 P, vec3 N) {
#if ILLUMINATION == 2 && TRANSMISSION && HAS_TRANSMISSION_MAP
    v_pbr_transmission = pbr_transmission;
#endif
#if ILLUMINATION == 2 && TRANSMISSION && HAS_THICKNESS_MAP
    v_pbr_thickness = pbr_thickness;
#endif
#if HAS_COLOR
    vec3 D, S;
    illuminate_parts(P, N, D, S);
    v_diffuse = D;
    v_specular = S;
#if ILLUMINATION == 2 && HAS_MR_MAP
    v_pbr_metallic = pbr_metallic;
#endif
#if ILLUMINATION == 2
    v_specular0 = pbr_B;
#endif
#if TWO_SIDED
    illuminate_parts(P, -N, D, S);
    v_diffuse_back = D;
    v_specular_back = S;
#if ILLUMINATION == 2
    v_specular0_back = pbr_B;
#endif
#endif
#else
    v_intensity = illuminate(P, N);
#if TWO_SIDED
    v_intensity_back = illuminate(P, -N);
#endif
#endif
}
