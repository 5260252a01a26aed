// glTF's material pictures read per texel as data (half floats, never sRGB-decoded): the
// metallicRoughnessTexture (B the metallic, G the roughness, which brdf_pars.glsl's factors multiply) and
// the occlusionTexture (R; the ambient light is multiplied by 1 + strength*(R - 1)), under glTF's BRDF
// (ILLUMINATION 2) and under the classic mapping of its factors (phong, blinn: brdf_pars.glsl's
// classic_set_texel), and thin glass's transmissionTexture (R, times the factor t) and thicknessTexture
// (G, times thicknessFactor, brdf_pars.glsl's pbr_set_transmission and pbr_set_thickness; only with
// TRANSMISSION, under glTF's BRDF). Read where the shading
// model evaluates: per pixel in Phong (texture(), the GL's own mip level), and in the vertex stage of
// Gouraud (at the vertex's UV) and flat (at the facet centroid's UV), with textureLod at level 0, since
// a vertex stage has no derivatives to pick a level from. Reads HAS_MR_MAP, HAS_OCCLUSION_MAP,
// HAS_TRANSMISSION_MAP, HAS_THICKNESS_MAP and their *_UV2 (color_pars.glsl, default 0).
// Provides: void read_material_maps(vec2 uv, vec2 uv2), uv the first texture coordinates, uv2 the second.
#pragma once
#include "color_pars.glsl"
#include "brdf_pars.glsl"

#if HAS_MR_MAP || HAS_OCCLUSION_MAP || (ILLUMINATION == 2 && (HAS_TRANSMISSION_MAP || HAS_THICKNESS_MAP))
#define MATERIAL_MAPS 1
#ifdef VERTEX_SHADER
#define MATERIAL_TEXEL(s, uv) textureLod(s, uv, 0.0)
#else
#define MATERIAL_TEXEL(s, uv) texture(s, uv)
#endif
#if HAS_MR_MAP
uniform sampler2D u_mr_map;
#endif
#if HAS_OCCLUSION_MAP
uniform sampler2D u_occlusion_map;
uniform float u_occlusion_strength;
#endif
#if HAS_TRANSMISSION_MAP
uniform sampler2D u_transmission_map;
#endif
#if HAS_THICKNESS_MAP
uniform sampler2D u_thickness_map;
#endif

void read_material_maps(vec2 uv, vec2 uv2) {
#if HAS_MR_MAP
    vec4 mr = MATERIAL_TEXEL(u_mr_map, MR_MAP_UV2 != 0 ? uv2 : uv);
#if ILLUMINATION == 2
    pbr_set_texel(mr.b, mr.g);
#else
    classic_set_texel(mr.b, mr.g);  // the classic mapping's kd, ks and n at this texel (brdf_pars.glsl)
#endif
#endif
#if HAS_OCCLUSION_MAP
    float ao = MATERIAL_TEXEL(u_occlusion_map, OCCLUSION_MAP_UV2 != 0 ? uv2 : uv).r;
#if ILLUMINATION == 2
    pbr_occlusion = 1.0 + u_occlusion_strength * (ao - 1.0);
#else
    classic_occlusion = 1.0 + u_occlusion_strength * (ao - 1.0);
#endif
#endif
#if HAS_TRANSMISSION_MAP
    pbr_set_transmission(MATERIAL_TEXEL(u_transmission_map, TRANSMISSION_MAP_UV2 != 0 ? uv2 : uv).r);
#endif
#if HAS_THICKNESS_MAP
    pbr_set_thickness(MATERIAL_TEXEL(u_thickness_map, THICKNESS_MAP_UV2 != 0 ? uv2 : uv).g);
#endif
}
// The call with the coordinates the program has: a_uv2 / v_uv2 exist only where some picture reads them.
#if HAS_UV2
#define READ_MATERIAL_MAPS(uv, uv2) read_material_maps(uv, uv2)
#else
#define READ_MATERIAL_MAPS(uv, uv2) read_material_maps(uv, uv)
#endif
#else
#define MATERIAL_MAPS 0
#endif
