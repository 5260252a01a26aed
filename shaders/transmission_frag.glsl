// Thin glass under glTF's BRDF (KHR_materials_transmission and _volume), approximately: one layer, blended
// as GLState.transmitting sets the blender, RGB = src + dst*src1:
//   src  = a * encode(E + (1 - t)*c_diff*(1 - f0)*D + f0*S + B)   (pbr_combine scales the diffuse part)
//   src1 = (1 - a) + a * t * c_diff * T,   c_diff = base*(1 - metallic),  T = u_volume_tint
// a the alpha blend's opacity (1 for an opaque or masked material), T = attenuation_color^(thickness /
// attenuation_distance) per channel (Beer-Lambert, computed once a material in Python; per texel here where a
// thickness picture is read, and t too where a transmission picture is: brdf_pars.glsl). What lies behind
// is seen unbent and unblurred: no refraction, no rough transmission, no Fresnel weight on the part let
// through. Like the alpha blend it mixes the encoded (clamped, sRGB where managed) colours.
// Reads TRANSMISSION (0: nothing here) and ILLUMINATION (only 2 has it).
// Provides: vec4 transmit(vec4 c), which the lit entry programs apply to encode_output's colour.
#pragma once
#include "brdf_pars.glsl"
#include "color_frag.glsl"
#include "alpha_frag.glsl"

#if TRANSMISSION && ILLUMINATION == 2
#if HAS_THICKNESS_MAP
// T per texel: attenuation_color^x, x = pbr_thickness (brdf_pars.glsl: thicknessFactor*G / attenuationDistance),
// 1 where x = 0 whatever the colour (GLSL leaves pow(0, 0) undefined) and 0 where a channel is 0 < x, as
// materials.volume_tint has it for one value a material.
uniform vec3 u_attenuation_color;
vec3 volume_tint() {
    float x = pbr_thickness;
    if (x <= 0.0) return vec3(1.0);
    vec3 c = u_attenuation_color;
    return mix(vec3(0.0), pow(max(c, vec3(1e-30)), vec3(x)), greaterThan(c, vec3(0.0)));
}
#define u_volume_tint volume_tint()
#else
uniform vec3 u_volume_tint;
#endif

vec4 transmit(vec4 c) {
#if ALPHA_BLEND
    float a = opacity();
#else
    float a = 1.0;
#endif
#if HAS_COLOR
    vec3 base = u_base_color * surface_color();
#else
    vec3 base = u_base_color;
#endif
    f_opacity = vec4(vec3(1.0 - a) + a * u_transmission * base * (1.0 - u_metallic) * u_volume_tint, 1.0);
    return vec4(a * c.rgb, c.a);
}
#endif
