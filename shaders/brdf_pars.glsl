// The illumination models beside the seed's Phong (illumination_pars.glsl), the only copy of each,
// selected by ILLUMINATION (lights_pars.glsl's default 0): 0 Phong (R.V), 1 Blinn-Phong, 2 glTF 2.0's
// metallic-roughness BRDF. A shading model evaluates whichever it is where it evaluated Phong.
//
// Blinn-Phong (1), OpenGL's fixed pipeline and three.js's MeshPhongMaterial: the specular term is
//   ks*Ip*max(N.H,0)^n,  H = normalize(L + V),  the same exponent n (shininess); the rest is Phong's.
//
// glTF's BRDF (2), as the specification's Appendix B writes it, alpha = roughness^2:
//   f = (1 - F)*c_diff/pi + F*D*Vis
//   D   = alpha^2 X(N.H) / (pi ((N.H)^2 (alpha^2 - 1) + 1)^2)
//   Vis = X(H.L) X(H.V) / ((|N.L| + sqrt(alpha^2 + (1 - alpha^2)(N.L)^2)) (|N.V| + sqrt(alpha^2 + (1 - alpha^2)(N.V)^2)))
//   F   = f0 + (1 - f0)(1 - |V.H|)^5,  c_diff = mix(base, 0, metallic),  f0 = mix(f0_ior, base, metallic)
// A punctual light adds pi*f*Ip*f_att*f_spot*max(N.L,0): the pi makes a rough white dielectric's
// diffuse kd*Ip*N.L with kd = base, Lambert's term, up to its (1 - F). The ambient Ia adds Ia times the
// BRDF's directional albedo (shadeview/core/brdf_albedo.py, a table read bilinearly).
// F is linear in f0, so the lit point's sums split into three that the material combines, exactly:
//   I = c_diff*(1 - f0)*D + f0*S + B
// D the diffuse weight, S the part f0 scales, B the rest. base = base_color times the surface colour C,
// which (like the classic model's C) varies per pixel: flat and Gouraud hand the three sums on, and the
// fragment combines them (pbr_combine). B has no room in direct_light's two sums: it is accumulated in
// pbr_B, which illuminate_parts zeroes first.
#pragma once
#include "lights_pars.glsl"
#include "color_pars.glsl"
#ifndef TRANSMISSION
#define TRANSMISSION 0
#endif
#ifndef SHEEN
#define SHEEN 0
#endif
#ifndef CLEARCOAT
#define CLEARCOAT 0
#endif

// Between the two: H along N when L = -V (no half vector), where N.H is then a cosine like any other.
vec3 half_vector(vec3 L, vec3 V, vec3 N) {
    vec3 H = L + V;
    float h = length(H);
    return h > 0.0 ? H / h : N;
}

#if ILLUMINATION == 2
#define PI 3.14159265358979323846
// shadeview/core/brdf_albedo.py's SIZE and ALPHA_MIN.
#define BRDF_TABLE_SIZE 32
#define ALPHA_MIN 1e-3
uniform vec3 u_base_color;
uniform float u_metallic;
uniform float u_roughness;
#ifdef F0_COLOR
uniform vec3 u_f0;  // a dielectric's, from its ior and KHR_materials_specular's factors (vec3(u_f0) is u_f0)
#else
uniform float u_f0;  // a dielectric's, from its ior
#endif
#if TRANSMISSION
uniform float u_transmission;  // KHR_materials_transmission's factor t
#if HAS_TRANSMISSION_MAP
// A transmission picture (material_maps_pars.glsl) makes t per texel, as a metallic-roughness picture makes the
// metallic (below): pbr_combine and transmit read pbr_transmission, the factor times the texel's R.
float pbr_transmission = 0.0;
void pbr_set_transmission(float r) {
    pbr_transmission = u_transmission * r;
}
#define u_transmission pbr_transmission
#endif
#if HAS_THICKNESS_MAP
// A thickness picture: the volume's thickness per texel, thicknessFactor times its G, in units of the
// attenuation distance (u_thickness is thicknessFactor / attenuationDistance, 0 at glTF's infinite distance),
// which transmission_frag.glsl's tint raises the attenuation colour to.
uniform float u_thickness;
float pbr_thickness = 0.0;
void pbr_set_thickness(float g) {
    pbr_thickness = u_thickness * g;
}
#endif
#endif
// A metallic-roughness picture (HAS_MR_MAP) makes the roughness vary per texel: the table is then read whole.
#ifndef PBR_ROUGHNESS_PER_PIXEL
#define PBR_ROUGHNESS_PER_PIXEL HAS_MR_MAP
#endif
#if HAS_AMBIENT && PBR_ROUGHNESS_PER_PIXEL
uniform sampler2D u_brdf_albedo;  // RGB: A, B, E_d at (N.V, roughness) nodes, x along N.V
#elif HAS_AMBIENT
// The table's row at the material's roughness, (A, B, E_d) at the N.V nodes, interpolated along roughness
// on the host (gpu/uniforms.py) as pbr_albedo would here: two reads a fragment instead of four texel
// fetches, which were most of pbr's cost over phong on llvmpipe (benchmarks/illumination_cost.md).
// A roughness that varies per pixel (PBR_ROUGHNESS_PER_PIXEL) reads the whole table instead.
uniform vec3 u_brdf_row[BRDF_TABLE_SIZE];
#endif

vec3 pbr_B;

#if SHEEN
// KHR_materials_sheen (SHEEN, only where the sheen colour is not 0), a layer over the base:
//   f = f_sheen + f_base * (1 - max3(sheenColor) * max(E(N.V), E(N.L)))    the spec's albedo scaling
//   f_sheen = sheenColor * D * Vis,  alpha = sheenRoughness^2 (floored at ALPHA_MIN)
//   D   = (2 + 1/alpha) sin(theta_h)^(1/alpha) / (2 pi)                    "Charlie" (Estevez and Kulla)
//   Vis = min(1, 1 / ((1 + Lambda(N.V) + Lambda(N.L)) 4 |N.V| N.L))         their visibility, clamped at 1 as the
//   Sample Renderer clamps it (finite where N.V is 0); E the lobe's directional albedo
// (shadeview/core/sheen_albedo.py), its row at the material's sheen roughness. The sheen is no colour C scales,
// so it joins pbr_B; the scaling, a number a light, multiplies that light's E before the base's sums take it.
// The ambient Ia adds Ia * sheenColor * E(N.V), the base's ambient scaled by 1 - max3(sheenColor) * E(N.V).
// The scaling is floored at 0: E passes 1 at grazing views of the smoothest sheens.
uniform vec3 u_sheen_color;
uniform float u_sheen_roughness;
uniform float u_sheen_row[BRDF_TABLE_SIZE];

float sheen_E(float x) {
    float t = clamp(x, 0.0, 1.0) * float(BRDF_TABLE_SIZE - 1);
    int i = min(int(t), BRDF_TABLE_SIZE - 2);
    return mix(u_sheen_row[i], u_sheen_row[i + 1], t - float(i));
}

float sheen_max3() {
    return max(max(u_sheen_color.r, u_sheen_color.g), u_sheen_color.b);
}

float sheen_l(float x, float alpha) {
    float t = (1.0 - alpha) * (1.0 - alpha);
    float a = mix(21.5473, 25.3245, t);
    float b = mix(3.82987, 3.32435, t);
    float c = mix(0.19823, 0.16801, t);
    float d = mix(-1.97760, -1.27393, t);
    float e = mix(-4.32054, -4.85967, t);
    return a / (1.0 + b * pow(x, c)) + d * x + e;
}

float sheen_lambda(float x, float alpha) {
    return x < 0.5 ? exp(sheen_l(x, alpha)) : exp(2.0 * sheen_l(0.5, alpha) - sheen_l(1.0 - x, alpha));
}

// One light's sheen lobe, pi * f_sheen * N.L * E, into pbr_B; returns E scaled for the base layer.
vec3 sheen_light(vec3 N, vec3 L, vec3 V, vec3 H, float nl, vec3 E) {
    float alpha = max(u_sheen_roughness * u_sheen_roughness, ALPHA_MIN);
    float nv = min(abs(dot(N, V)), 1.0);
    float nh = dot(N, H);
    float d = (2.0 + 1.0 / alpha) * pow(max(1.0 - nh * nh, 0.0), 0.5 / alpha) / (2.0 * PI);
    float den = (1.0 + sheen_lambda(nv, alpha) + sheen_lambda(min(nl, 1.0), alpha)) * 4.0 * nv * nl;
    float vis = min(1.0, 1.0 / max(den, 1e-30));
    pbr_B += (PI * d * vis * nl) * u_sheen_color * E;
    return E * max(1.0 - sheen_max3() * max(sheen_E(nv), sheen_E(nl)), 0.0);
}
#endif

#if CLEARCOAT
// KHR_materials_clearcoat (CLEARCOAT, only where the factor c is not 0), a layer over the base and its sheen,
// as the extension writes it: coated = mix(material, D_c*Vis_c, c*F_c), that is
//   f = f_base * (1 - c*F_c) + c*F_c*D_c*Vis_c,   F_c = 0.04 + 0.96 (1 - |N.V|)^5   (N.V, not V.H: the spec's)
// D_c and Vis_c Appendix B's, of alpha_c = clearcoatRoughness^2 (floored at ALPHA_MIN), the coat's normal the
// shading normal (clearcoatNormalTexture is not read). The coat is no colour C scales: it joins pbr_B. The
// ambient Ia adds Ia*c*F_c*(A + B)(N.V, clearcoatRoughness), the coat lobe's directional albedo from the
// base's table (its row on the host), and scales the rest by 1 - c*F_c.
uniform float u_clearcoat;
uniform float u_clearcoat_roughness;
#if HAS_AMBIENT
uniform float u_coat_row[BRDF_TABLE_SIZE];  // A + B at the N.V nodes, at the coat's roughness
#endif

float coat_weight(vec3 N, vec3 V) {
    float u = 1.0 - min(abs(dot(N, V)), 1.0);
    float u2 = u * u;
    return u_clearcoat * (0.04 + 0.96 * (u2 * u2 * u));
}

// One light's coat lobe, pi * c*F_c*D_c*Vis_c * N.L * E, into pbr_B; returns E scaled for what lies beneath.
vec3 coat_light(vec3 N, vec3 L, vec3 V, vec3 H, float nl, vec3 E) {
    float w = coat_weight(N, V);
    float nh = dot(N, H);
    float vh = dot(V, H);
    if (nh > 0.0 && dot(H, L) > 0.0 && vh > 0.0) {
        float alpha = max(u_clearcoat_roughness * u_clearcoat_roughness, ALPHA_MIN);
        float a2 = alpha * alpha;
        float nv = abs(dot(N, V));
        float t = nh * nh * (a2 - 1.0) + 1.0;
        float g = (nl + sqrt(a2 + (1.0 - a2) * nl * nl)) * (nv + sqrt(a2 + (1.0 - a2) * nv * nv));
        pbr_B += (w * a2 * nl / (t * t * g)) * E;
    }
    return E * (1.0 - w);
}
#endif

#if HAS_MR_MAP
// A metallic-roughness picture (material_maps_pars.glsl) makes the material per texel: the functions below
// read pbr_metallic and pbr_roughness, the factors u_metallic and u_roughness times the texel, where they
// read the uniforms (the macros after pbr_set_texel), their bodies unchanged. A shading model sets them
// before it evaluates (per pixel, per vertex or at the facet's centroid).
float pbr_metallic = 0.0;
float pbr_roughness = 0.0;
void pbr_set_texel(float metallic, float roughness) {
    pbr_metallic = u_metallic * metallic;
    pbr_roughness = u_roughness * roughness;
}
#define u_metallic pbr_metallic
#define u_roughness pbr_roughness
#endif
#if HAS_OCCLUSION_MAP
float pbr_occlusion = 1.0;  // what multiplies the ambient light (illumination_pars.glsl), glTF's occlusion
#endif

float pbr_alpha() {
    return max(u_roughness * u_roughness, ALPHA_MIN);
}

// One punctual light, E = f*Ip (its attenuation and cone in f), into the three sums. With
// alpha^2 = a2, t = (N.H)^2 (a2 - 1) + 1, and Vis's two factors (|N.L| + sqrt(a2 + (1 - a2)(N.L)^2)) = gl
// and the same in N.V = gv:  pi*D*Vis*N.L = a2 N.L / (t^2 gl gv), the pi of the light's sum cancelling D's
// 1/pi, in one division; D's X(N.H) and Vis's X(H.L) X(H.V) zero it. Mesa unrolls the light loop and
// shares N.V's factor gv between the lights (common subexpressions), so it is written once here.
void pbr_light(vec3 N, vec3 L, vec3 V, vec3 E, inout vec3 D, inout vec3 S) {
    float nl = dot(N, L);
    if (nl <= 0.0) return;
    vec3 H = half_vector(L, V, N);
#if CLEARCOAT
    E = coat_light(N, L, V, H, nl, E);
#endif
#if SHEEN
    E = sheen_light(N, L, V, H, nl, E);
#endif
    float alpha = pbr_alpha();
    float a2 = alpha * alpha;
    float vh = dot(V, H);
    float u = 1.0 - min(abs(vh), 1.0);
    float u2 = u * u;
    float s = u2 * u2 * u;  // (1 - |V.H|)^5 in three products: pow is exp2(log2) on llvmpipe
    // pi * (1/pi) * (1 - s): the pi of the light's sum cancels the diffuse lobe's 1/pi
    D += (1.0 - s) * nl * E;
    float nh = dot(N, H);
    if (nh <= 0.0 || dot(H, L) <= 0.0 || vh <= 0.0) return;
    float nv = abs(dot(N, V));
    float b = 1.0 - a2;
    float t = nh * nh * (a2 - 1.0) + 1.0;
    float g = (nl + sqrt(a2 + b * nl * nl)) * (nv + sqrt(a2 + b * nv * nv));
    float spec = a2 * nl / (t * t * g);
    S += (spec * (1.0 - s)) * E;
    pbr_B += (spec * s) * E;
}

#if HAS_AMBIENT && PBR_ROUGHNESS_PER_PIXEL
// (A, B, E_d) at N.V and the roughness: the table's four nearest nodes, weighed in float32 here
// (texelFetch, not the GL's filter, whose weights may have 8 bits).
vec3 pbr_albedo(float nv) {
    float n1 = float(BRDF_TABLE_SIZE - 1);
    vec2 x = vec2(clamp(nv, 0.0, 1.0), clamp(u_roughness, 0.0, 1.0)) * n1;
    ivec2 i = min(ivec2(floor(x)), ivec2(BRDF_TABLE_SIZE - 2));
    vec2 f = x - vec2(i);
    vec3 lo = mix(texelFetch(u_brdf_albedo, i, 0).rgb, texelFetch(u_brdf_albedo, i + ivec2(0, 1), 0).rgb, f.y);
    vec3 hi = mix(texelFetch(u_brdf_albedo, i + ivec2(1, 0), 0).rgb,
                  texelFetch(u_brdf_albedo, i + ivec2(1, 1), 0).rgb, f.y);
    return mix(lo, hi, f.x);
}
#elif HAS_AMBIENT
// The same along N.V in the material's row (its roughness's interpolation done on the host).
vec3 pbr_albedo(float nv) {
    float x = clamp(nv, 0.0, 1.0) * float(BRDF_TABLE_SIZE - 1);
    int i = min(int(x), BRDF_TABLE_SIZE - 2);
    return mix(u_brdf_row[i], u_brdf_row[i + 1], x - float(i));
}
#endif

#if HAS_AMBIENT
// A uniform environment of radiance Ia: Ia times the directional albedo, split as the lights are.
void pbr_ambient(vec3 N, vec3 V, vec3 Ia, inout vec3 D, inout vec3 S) {
    vec3 t = pbr_albedo(dot(N, V));
#if CLEARCOAT
    float w = coat_weight(N, V);
    float x = clamp(dot(N, V), 0.0, 1.0) * float(BRDF_TABLE_SIZE - 1);
    int i = min(int(x), BRDF_TABLE_SIZE - 2);
    pbr_B += Ia * (w * mix(u_coat_row[i], u_coat_row[i + 1], x - float(i)));
    Ia *= 1.0 - w;
#endif
#if SHEEN
    float e = sheen_E(dot(N, V));
    pbr_B += Ia * u_sheen_color * e;
    Ia *= max(1.0 - sheen_max3() * e, 0.0);
#endif
    D += Ia * t.z;
    S += Ia * t.x;
    pbr_B += Ia * t.y;
}
#endif

// The material at a fragment (C its surface colour) combines the three sums.
vec3 pbr_combine(vec3 C, vec3 D, vec3 S, vec3 B) {
    vec3 base = u_base_color * C;
    vec3 c_diff = base * (1.0 - u_metallic);
    vec3 f0 = mix(vec3(u_f0), base, u_metallic);
#if TRANSMISSION
    // thin glass (transmission_frag.glsl): the diffuse part keeps 1 - t, the specular stays whole
    return c_diff * (1.0 - f0) * D * (1.0 - u_transmission) + f0 * S + B;
#else
    return c_diff * (1.0 - f0) * D + f0 * S + B;
#endif
}
#endif

#if ILLUMINATION != 2 && HAS_MR_MAP
// The classic mapping of glTF's metallic-roughness (loaders/materials.py's pbr_keys) per texel, where the
// picture is read (material_maps_pars.glsl): with m and r the factors times the texel's B and G,
// kd = b(1 - m), ks = 0.04(1 - m) + b m, n = Blinn's 2/alpha^2 - 2 at alpha = r^2, a quarter of it, in
// [1, 1e4]; ka = b stays the host's (u_ambient). The Phong formula then reads these where it reads the
// uniforms (the macros below, after lights_pars.glsl declared them), its body unchanged.
uniform vec3 u_base_color;
uniform float u_metallic;
uniform float u_roughness;
vec3 classic_kd = vec3(0.0);
vec3 classic_ks = vec3(0.0);
float classic_shininess = 1.0;
void classic_set_texel(float metallic, float roughness) {
    float m = clamp(u_metallic * metallic, 0.0, 1.0);
    float r = clamp(u_roughness * roughness, 0.0, 1.0);
    classic_kd = u_base_color * (1.0 - m);
    classic_ks = vec3(0.04 * (1.0 - m)) + u_base_color * m;
    float r2 = r * r;
    classic_shininess = clamp((2.0 / max(r2 * r2, 1e-8) - 2.0) / 4.0, 1.0, 1e4);
}
#define u_kd classic_kd
#define u_ks classic_ks
#define u_shininess classic_shininess
#endif
#if ILLUMINATION != 2 && HAS_OCCLUSION_MAP
float classic_occlusion = 1.0;  // what multiplies ka*Ia (illumination_pars.glsl), glTF's occlusion
#endif
