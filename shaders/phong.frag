#version 330 core
// Phong shading: the interpolated normal is renormalised, then lit per pixel.
#include "illumination.glsl"
#include "output.glsl"

in vec3 v_pos;
in vec3 v_normal;

void main() {
    // Opposite vertex normals can interpolate to zero; keep any unit vector then.
    float len = length(v_normal);
    vec3 N = len > 0.0 ? v_normal / len : vec3(0.0, 0.0, 1.0);
    f_color = encode_output(illuminate(v_pos, N));
}
