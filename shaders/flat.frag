#version 330 core
// Flat shading: the facet's intensity from its provoking vertex, clamped once.
#include "output.glsl"

flat in vec3 v_intensity;

void main() {
    f_color = encode_output(v_intensity);
}
