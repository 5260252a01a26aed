// The Phong illumination model, evaluated at one point: the only copy of it.
//   I = ka*Ia + sum f_att * f_spot * (kd*Ip*max(N.L,0) + ks*Ip*max(R.V,0)^n)
// Provides: vec3 illuminate(vec3 P, vec3 N) with P relative to the mesh centre
// and N of unit length. The flat, Gouraud and Phong programs differ only in
// where they call it. Reads the defines of lights_pars.glsl, and
// GENERIC_LIGHT_LOOP (0): the benchmark's run-time loop (generic.frag) then
// gets the per-light pieces (phong_term, attenuation, spot_cone) to call.
#include "lights_pars.glsl"

// 0^0 is 1 by the formula's convention; GLSL leaves pow(0, 0) undefined.
float phong_power(float x, float n) {
    return n == 0.0 ? 1.0 : pow(max(x, 0.0), n);
}

#ifndef GENERIC_LIGHT_LOOP
#define GENERIC_LIGHT_LOOP 0
#endif

#if NUM_DIRECT_LIGHTS > 0 || GENERIC_LIGHT_LOOP
// One light's diffuse and specular term for the material (kd, ks, n), before
// attenuation and the cone. The specular lobe is 0 wherever the surface faces
// away from the light.
vec3 phong_term(vec3 N, vec3 L, vec3 V, vec3 Ip, vec3 kd, vec3 ks, float n) {
    float ndotl = dot(N, L);
    if (ndotl <= 0.0) return vec3(0.0);
    vec3 I = kd * Ip * ndotl;
#if HAS_SPECULAR
    vec3 R = 2.0 * ndotl * N - L;
    I += ks * Ip * phong_power(dot(R, V), n);
#endif
    return I;
}
#endif

#if NUM_DIRECT_LIGHTS > 0
vec3 direct_light(vec3 N, vec3 L, vec3 V, vec3 Ip) {
#if HAS_SPECULAR
    return phong_term(N, L, V, Ip, u_kd, u_ks, u_shininess);
#else
    return phong_term(N, L, V, Ip, u_kd, vec3(0.0), 0.0);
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

// Unit vector from P towards a light at Q, and the distance; zero when P == Q,
// where the light has no defined direction and contributes nothing.
vec3 towards(vec3 Q, vec3 P, out float d) {
    vec3 D = Q - P;
    d = length(D);
    return d > 0.0 ? D / d : vec3(0.0);
}

vec3 illuminate(vec3 P, vec3 N) {
    vec3 I = vec3(0.0);
#if HAS_AMBIENT
    I += u_ambient;
#endif
#if HAS_SPECULAR
    float eye_d;
    vec3 V = towards(u_eye, P, eye_d);
#else
    vec3 V = vec3(0.0);
#endif
#if NUM_DIR_LIGHTS > 0
    for (int i = 0; i < NUM_DIR_LIGHTS; ++i) {
        I += direct_light(N, u_dir_L[i], V, u_dir_I[i]);
    }
#endif
#if NUM_POINT_LIGHTS > 0
    for (int i = 0; i < NUM_POINT_LIGHTS; ++i) {
        float d;
        vec3 L = towards(u_point_pos[i], P, d);
        vec3 c = direct_light(N, L, V, u_point_I[i]);
#if HAS_ATTENUATION
        c *= attenuation(u_point_att[i], d);
#endif
        I += c;
    }
#endif
#if NUM_SPOT_LIGHTS > 0
    for (int i = 0; i < NUM_SPOT_LIGHTS; ++i) {
        float d;
        vec3 L = towards(u_spot_pos[i], P, d);
        float cos_g = dot(-L, u_spot_dir[i]);
        if (cos_g < u_spot_cos_cutoff[i]) continue;
        float f = spot_cone(cos_g, u_spot_cos_cutoff[i], SPOT_COS_INNER(i), SPOT_EXPONENT_OF(i));
        vec3 c = direct_light(N, L, V, u_spot_I[i]) * f;
#if HAS_ATTENUATION
        c *= attenuation(u_spot_att[i], d);
#endif
        I += c;
    }
#endif
    return I;
}
