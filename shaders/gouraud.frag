#version 330 core
// Gouraud shading: the interpolated vertex intensity, clamped once.
#include "output.glsl"

in vec3 v_intensity;

void main() {
    f_color = encode_output(v_intensity);
}
