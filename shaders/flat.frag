#version 330 core
// Flat shading, pass 2: the facet's intensity, clamped once.
#include "output.glsl"

flat in vec3 v_intensity;

void main() {
    f_color = encode_output(v_intensity);
}
