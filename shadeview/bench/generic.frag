#version 330 core
// BENCHMARK ONLY: the "no skip" light loop that shadeview does not ship.
// It loops at run time over MAX_LIGHTS with a uniform count and a branch on
// each light's type, and always evaluates specular, attenuation and the cone.
// `shadeview bench` times it against the specialised programs.
#include "output.glsl"
#define MAX_LIGHTS 8

uniform int u_num_lights;
uniform int u_type[MAX_LIGHTS];  // 0 ambient, 1 directional, 2 point, 3 spot
uniform vec3 u_pos[MAX_LIGHTS];
uniform vec3 u_dir[MAX_LIGHTS];  // the way a directional or spot light travels, unit
uniform vec3 u_I[MAX_LIGHTS];
uniform vec3 u_att[MAX_LIGHTS];
uniform float u_cos_cutoff[MAX_LIGHTS];
uniform float u_cos_inner[MAX_LIGHTS];
uniform float u_exponent[MAX_LIGHTS];
uniform vec3 u_ka;
uniform vec3 u_kd;
uniform vec3 u_ks;
uniform float u_shininess;
uniform vec3 u_eye;

in vec3 v_pos;
in vec3 v_normal;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(u_eye - v_pos);
    vec3 I = vec3(0.0);
    for (int i = 0; i < MAX_LIGHTS; ++i) {
        if (i >= u_num_lights) break;
        if (u_type[i] == 0) { I += u_ka * u_I[i]; continue; }
        vec3 L;
        float f = 1.0;
        if (u_type[i] == 1) {
            L = -u_dir[i];
        } else {
            vec3 D = u_pos[i] - v_pos;
            float d = length(D);
            L = d > 0.0 ? D / d : vec3(0.0);
            f = 1.0 / max(u_att[i].x + u_att[i].y * d + u_att[i].z * d * d, 1e-30);
            if (u_type[i] == 3) {
                float cos_g = dot(-L, u_dir[i]);
                f *= cos_g < u_cos_cutoff[i] ? 0.0 : (u_exponent[i] == 0.0 ? 1.0 : pow(max(cos_g, 0.0), u_exponent[i]));
                if (u_cos_inner[i] > u_cos_cutoff[i]) f *= smoothstep(u_cos_cutoff[i], u_cos_inner[i], cos_g);
            }
        }
        float ndotl = dot(N, L);
        if (ndotl <= 0.0) continue;
        vec3 R = 2.0 * ndotl * N - L;
        float rv = max(dot(R, V), 0.0);
        float lobe = u_shininess == 0.0 ? 1.0 : pow(rv, u_shininess);
        I += f * (u_kd * u_I[i] * ndotl + u_ks * u_I[i] * lobe);
    }
    f_color = encode_output(I);
}
