// The Phong illumination model, evaluated at one point: the only copy of it.
//   I = C*(ka*Ia + sum f_att*f_spot*kd*Ip*max(N.L,0)) + sum f_att*f_spot*ks*Ip*max(R.V,0)^n
// Provides: vec3 illuminate(vec3 P, vec3 N), the whole formula with C = 1, and
// illuminate_parts(P, N, out D, out S): the ambient and diffuse sum D, which the
// surface colour C multiplies, and the specular sum S apart. P is relative to
// the scene's centre and N of unit length. The flat, Gouraud and Phong
// programs differ only in where they call it. Reads the defines of lights_pars.glsl, and
// GENERIC_LIGHT_LOOP (0): the benchmark's run-time loop (generic.frag) then
// gets the per-light pieces (phong_term, attenuation, spot_cone) to call.
// A light that casts shadows (shadows_pars.glsl) has its weight f multiplied by its
// visibility at P, 0 or 1: a hidden point loses that light's diffuse and specular terms.
// ILLUMINATION (brdf_pars.glsl) puts Blinn-Phong's or glTF's BRDF where Phong's formula is.
#pragma once
#include "lights_pars.glsl"
#include "brdf_pars.glsl"
#include "shadows_pars.glsl"

// 0^0 is 1 by the formula's convention; GLSL leaves pow(0, 0) undefined.
float phong_power(float x, float n) {
    return n == 0.0 ? 1.0 : pow(max(x, 0.0), n);
}

#ifndef GENERIC_LIGHT_LOOP
#define GENERIC_LIGHT_LOOP 0
#endif

#if NUM_DIRECT_LIGHTS > 0 || GENERIC_LIGHT_LOOP
// One light's diffuse term for the material (kd, ks, n), and its specular term
// in `spec`, before attenuation and the cone. The specular lobe is 0 wherever
// the surface faces away from the light.
vec3 phong_term(vec3 N, vec3 L, vec3 V, vec3 Ip, vec3 kd, vec3 ks, float n, out vec3 spec) {
    spec = vec3(0.0);
    float ndotl = dot(N, L);
    if (ndotl <= 0.0) return vec3(0.0);
    vec3 I = kd * Ip * ndotl;
#if HAS_SPECULAR && ILLUMINATION == 1
    spec = ks * Ip * phong_power(dot(N, half_vector(L, V, N)), n);
#elif HAS_SPECULAR
    vec3 R = 2.0 * ndotl * N - L;
    spec = ks * Ip * phong_power(dot(R, V), n);
#endif
    return I;
}
#endif

#if NUM_DIRECT_LIGHTS > 0
// Adds one light, weighted by f (attenuation and cone), to the two sums.
void direct_light(vec3 N, vec3 L, vec3 V, vec3 Ip, float f, inout vec3 D, inout vec3 S) {
#if ILLUMINATION == 2
    pbr_light(N, L, V, f * Ip, D, S);
#else
    vec3 spec;
#if HAS_SPECULAR
    vec3 diff = phong_term(N, L, V, Ip, u_kd, u_ks, u_shininess, spec);
#else
    vec3 diff = phong_term(N, L, V, Ip, u_kd, vec3(0.0), 0.0, spec);
#endif
    D += f * diff;
    S += f * spec;
#endif
}
#endif

#if NUM_SPOT_LIGHTS > 0 || GENERIC_LIGHT_LOOP
// f_spot inside the cone (the caller has checked cos_g >= cos_cutoff), with
// the exponent and the smooth edge only where the variant has them.
float spot_cone(float cos_g, float cos_cutoff, float cos_inner, float exponent) {
    float f = 1.0;
#if SPOT_EXPONENT
    f *= phong_power(cos_g, exponent);
#endif
#if SPOT_SMOOTH
    // inner == cutoff means a hard edge, where smoothstep is undefined.
    if (cos_inner > cos_cutoff)
        f *= smoothstep(cos_cutoff, cos_inner, cos_g);
#endif
    return f;
}
#endif

#if NUM_SPOT_LIGHTS > 0 && SPOT_GLTF
// f_spot of a spot whose falloff is glTF's (KHR_lights_punctual's reference code): t squared, t rising
// linearly in cos g from the cutoff to the inner cone, the denominator floored at 0.001 as there.
float spot_cone_gltf(float cos_g, float cos_cutoff, float cos_inner, float exponent) {
    float t = clamp((cos_g - cos_cutoff) / max(0.001, cos_inner - cos_cutoff), 0.0, 1.0);
#if SPOT_EXPONENT
    return phong_power(cos_g, exponent) * t * t;  // an exponent the scene gives it, as spot_cone's
#else
    return t * t;
#endif
}
#endif

#if HAS_ATTENUATION
float attenuation(vec3 att, float d) {
    float denom = 0.0;
#if ATT_CONSTANT
    denom += att.x;
#else
    denom += 1.0;
#endif
#if ATT_LINEAR
    denom += att.y * d;
#endif
#if ATT_QUADRATIC
    denom += att.z * d * d;
#endif
    // A light exactly on the surface with c = 0 would divide by zero, and then
    // inf * 0 = NaN. The floor must be a normal float: llvmpipe flushes
    // denormals (1e-38 is one) to zero, which the stress suite caught.
    return 1.0 / max(denom, 1e-30);
}
#endif

#if ATT_RANGE
// glTF's range window, which f_att multiplies: clamp(1 - (d/range)^4, 0, 1), 0 from d = range on, as
// KHR_lights_punctual recommends; range 0 is a light without one.
float range_window(float range, float d) {
    if (range <= 0.0) return 1.0;
    float x = d / range;
    return clamp(1.0 - x * x * x * x, 0.0, 1.0);
}
#endif

// Unit vector from P towards a light at Q, and the distance; zero when P == Q,
// where the light has no defined direction and contributes nothing.
vec3 towards(vec3 Q, vec3 P, out float d) {
    vec3 D = Q - P;
    d = length(D);
    return d > 0.0 ? D / d : vec3(0.0);
}

void illuminate_parts(vec3 P, vec3 N, out vec3 D, out vec3 S) {
    D = vec3(0.0);
    S = vec3(0.0);
#if HAS_AMBIENT && ILLUMINATION != 2 && HAS_OCCLUSION_MAP
    D += u_ambient * classic_occlusion;  // occlusion dims the ambient term alone
#elif HAS_AMBIENT && ILLUMINATION != 2
    D += u_ambient;
#endif
#if HAS_SPECULAR || ILLUMINATION == 2
    float eye_d;
    vec3 V = towards(u_eye, P, eye_d);
#else
    vec3 V = vec3(0.0);
#endif
#if ILLUMINATION == 2
    pbr_B = vec3(0.0);
#if HAS_AMBIENT && HAS_OCCLUSION_MAP
    pbr_ambient(N, V, u_ambient * pbr_occlusion, D, S);  // occlusion dims the ambient term alone
#elif HAS_AMBIENT
    pbr_ambient(N, V, u_ambient, D, S);
#endif
#endif
#if NUM_DIR_LIGHTS > 0
    for (int i = 0; i < NUM_DIR_LIGHTS; ++i) {
#if DIR_SHADOWS
        vec3 L = u_dir_L[i];
        direct_light(N, L, V, u_dir_I[i], visibility_dir(i, P, dot(N, L)), D, S);
#else
        direct_light(N, u_dir_L[i], V, u_dir_I[i], 1.0, D, S);
#endif
    }
#endif
#if NUM_POINT_LIGHTS > 0
    for (int i = 0; i < NUM_POINT_LIGHTS; ++i) {
        float d;
        vec3 L = towards(u_point_pos[i], P, d);
        float f = 1.0;
#if HAS_ATTENUATION
        f = attenuation(u_point_att[i], d);
#endif
#if ATT_RANGE
        f *= range_window(u_point_range[i], d);
#endif
#if POINT_SHADOWS
        f *= visibility_point(i, P, dot(N, L));
#endif
        direct_light(N, L, V, u_point_I[i], f, D, S);
    }
#endif
#if NUM_SPOT_LIGHTS > 0
    for (int i = 0; i < NUM_SPOT_LIGHTS; ++i) {
        float d;
        vec3 L = towards(u_spot_pos[i], P, d);
        float cos_g = dot(-L, u_spot_dir[i]);
        if (cos_g < u_spot_cos_cutoff[i]) continue;
#if SPOT_GLTF
        float f = u_spot_gltf[i] > 0.5
            ? spot_cone_gltf(cos_g, u_spot_cos_cutoff[i], SPOT_COS_INNER(i), SPOT_EXPONENT_OF(i))
            : spot_cone(cos_g, u_spot_cos_cutoff[i], SPOT_COS_INNER(i), SPOT_EXPONENT_OF(i));
#else
        float f = spot_cone(cos_g, u_spot_cos_cutoff[i], SPOT_COS_INNER(i), SPOT_EXPONENT_OF(i));
#endif
#if HAS_ATTENUATION
        f *= attenuation(u_spot_att[i], d);
#endif
#if ATT_RANGE
        f *= range_window(u_spot_range[i], d);
#endif
#if SPOT_SHADOWS
        f *= visibility_spot(i, P, dot(N, L));
#endif
        direct_light(N, L, V, u_spot_I[i], f, D, S);
    }
#endif
}

vec3 illuminate(vec3 P, vec3 N) {
    vec3 D, S;
    illuminate_parts(P, N, D, S);
#if ILLUMINATION == 2
    return pbr_combine(vec3(1.0), D, S, pbr_B);
#else
    return D + S;
#endif
}

// SHADOW_MASK (defined by shadow_mask.frag, the shadow-mask pass): what one light gives a point, as that
// pass writes it in red: 0 it reaches it, 1 attached shadow (N·L <= 0), 2 cast shadow, 3 outside the spot's
// cone (shadows.py's codes), the light being u_mask_index among those of type u_mask_type (0 directional,
// 1 point, 2 spot).
#ifdef SHADOW_MASK
uniform int u_mask_type;
uniform int u_mask_index;
float shadow_code(vec3 P, vec3 N) {
    float d;
    int i = u_mask_index;
#if DIR_SHADOWS
    if (u_mask_type == 0) {
        float ndotl = dot(N, u_dir_L[i]);
        return ndotl <= 0.0 ? 1.0 : (visibility_dir(i, P, ndotl) > 0.0 ? 0.0 : 2.0);
    }
#endif
#if POINT_SHADOWS
    if (u_mask_type == 1) {
        float ndotl = dot(N, towards(u_point_pos[i], P, d));
        return ndotl <= 0.0 ? 1.0 : (visibility_point(i, P, ndotl) > 0.0 ? 0.0 : 2.0);
    }
#endif
#if SPOT_SHADOWS
    if (u_mask_type == 2) {
        vec3 L = towards(u_spot_pos[i], P, d);
        if (dot(-L, u_spot_dir[i]) < u_spot_cos_cutoff[i]) return 3.0;
        float ndotl = dot(N, L);
        return ndotl <= 0.0 ? 1.0 : (visibility_spot(i, P, ndotl) > 0.0 ? 0.0 : 2.0);
    }
#endif
    return 0.0;
}
#endif
