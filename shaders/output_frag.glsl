// The last step of every lit fragment: the exposure and the tone map where the
// scene sets them, the single clamp to [0, 1], then the optional sRGB encoding;
// unclamped (HDR) output, the terms' linear values, takes none of the four.
// Reads CLAMP_OUTPUT (default 1), SRGB_OUTPUT (0), NONFINITE_FLAG (0), EXPOSURE
// (0: none; 1: I times u_exposure), TONE_MAP (0: none; 1: Khronos PBR Neutral).
// Provides: vec4 encode_output(vec3 I) and f_color.
#pragma once
#include "srgb_pars.glsl"

#ifndef CLAMP_OUTPUT
#define CLAMP_OUTPUT 1
#endif
#ifndef SRGB_OUTPUT
#define SRGB_OUTPUT 0
#endif
#ifndef NONFINITE_FLAG
#define NONFINITE_FLAG 0
#endif
#ifndef EXPOSURE
#define EXPOSURE 0
#endif
#ifndef TONE_MAP
#define TONE_MAP 0
#endif

#if EXPOSURE
uniform float u_exposure;  // render.exposure
#endif

#if TONE_MAP == 1
// Khronos PBR Neutral (KhronosGroup/ToneMapping, PBR_Neutral's specification): linear in, linear in [0, 1] out;
// colours below the start of compression K_s = 0.8 - 0.04 keep their hue and only lose the offset f, brighter
// ones are compressed toward white, desaturated at the rate K_d = 0.15.
vec3 khronos_neutral(vec3 c) {
    const float Ks = 0.8 - 0.04;
    const float Kd = 0.15;
    float x = min(c.r, min(c.g, c.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    c -= offset;
    float peak = max(c.r, max(c.g, c.b));
    if (peak < Ks) return c;
    const float d = 1.0 - Ks;
    float new_peak = 1.0 - d * d / (peak + d - Ks);
    c *= new_peak / peak;
    float g = 1.0 - 1.0 / (Kd * (peak - new_peak) + 1.0);
    return mix(c, vec3(new_peak), g);
}
#endif

layout(location = 0) out vec4 f_color;  // alpha 1 marks covered pixels

#if NONFINITE_FLAG
// The exponent bits, not isnan/isinf: a compiler may assume floats are finite
// and fold those away, and clamp or min would already have hidden a NaN
// (llvmpipe turns it into 0 or 3.4e38), so the test must come first.
bool nonfinite(vec3 I) {
    uvec3 e = floatBitsToUint(I) & uvec3(0x7F800000u);
    return any(equal(e, uvec3(0x7F800000u)));
}
#endif

vec4 encode_output(vec3 I) {
#if NONFINITE_FLAG
    // Alpha 1 is coverage; 2 marks a covered pixel whose intensity was NaN or Inf.
    float alpha = nonfinite(I) ? 2.0 : 1.0;
#else
    float alpha = 1.0;
#endif
#if CLAMP_OUTPUT
#if EXPOSURE
    I *= u_exposure;
#endif
#if TONE_MAP == 1
    I = khronos_neutral(I);
#endif
    vec3 c = clamp(I, 0.0, 1.0);
#if SRGB_OUTPUT
    c = srgb_encode(c);
#endif
#else
    // Unclamped (HDR) output stays finite: overflow saturates at the float maximum.
    vec3 c = min(I, vec3(3.4e38));
#endif
    return vec4(c, alpha);
}
