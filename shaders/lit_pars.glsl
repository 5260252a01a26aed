// The lit sums handed from a vertex to the fragments, for the models that
// evaluate the illumination before rasterisation (flat and Gouraud), declared
// once. Reads LIT_INTERPOLATION, the entry program's one real difference:
// `flat` (the facet's provoking vertex carries its value unchanged) or
// `smooth` (interpolated, perspective-correct); the stage (shaderlib's
// VERTEX_SHADER): `out` in the vertex stage and `in` in the fragment stage
// (lit_vert.glsl, lit_frag.glsl); HAS_COLOR and TWO_SIDED.
// With a surface colour the ambient+diffuse sum D and the specular sum S travel
// apart, so that C multiplies D alone; without one their sum travels, one
// varying fewer (varyings, not arithmetic, are llvmpipe's cost). glTF's BRDF (ILLUMINATION 2) hands on
// a third sum, v_specular0 (brdf_pars.glsl's B), since its f0 varies with C.
#pragma once
#include "sides_pars.glsl"
#include "color_pars.glsl"
#include "lights_pars.glsl"

#ifdef VERTEX_SHADER
#define LIT_DIRECTION out
#else
#define LIT_DIRECTION in
#endif

#if HAS_COLOR
LIT_INTERPOLATION LIT_DIRECTION vec3 v_diffuse;
LIT_INTERPOLATION LIT_DIRECTION vec3 v_specular;
#if TWO_SIDED
LIT_INTERPOLATION LIT_DIRECTION vec3 v_diffuse_back;
LIT_INTERPOLATION LIT_DIRECTION vec3 v_specular_back;
#endif
#if ILLUMINATION == 2 && HAS_MR_MAP
// The metallic read in the vertex stage (material_maps_pars.glsl), which pbr_combine reads in the fragment.
LIT_INTERPOLATION LIT_DIRECTION float v_pbr_metallic;
#endif
#if ILLUMINATION == 2
LIT_INTERPOLATION LIT_DIRECTION vec3 v_specular0;
#if TWO_SIDED
LIT_INTERPOLATION LIT_DIRECTION vec3 v_specular0_back;
#endif
#endif
#else
LIT_INTERPOLATION LIT_DIRECTION vec3 v_intensity;
#if TWO_SIDED
LIT_INTERPOLATION LIT_DIRECTION vec3 v_intensity_back;
#endif
#endif
// Thin glass's t and thickness read in the vertex stage (material_maps_pars.glsl), which transmit (and, with
// a surface colour, pbr_combine) read in the fragment, with or without a surface colour.
#if ILLUMINATION == 2 && TRANSMISSION && HAS_TRANSMISSION_MAP
LIT_INTERPOLATION LIT_DIRECTION float v_pbr_transmission;
#endif
#if ILLUMINATION == 2 && TRANSMISSION && HAS_THICKNESS_MAP
LIT_INTERPOLATION LIT_DIRECTION float v_pbr_thickness;
#endif
