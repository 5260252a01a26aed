#version 330 core
// Flat shading: the facet's intensity from its provoking vertex, clamped once.
// Differs from gouraud.frag in the interpolation alone.
#define LIT_INTERPOLATION flat
#include "output.glsl"
#include "lit_frag.glsl"

void main() {
    f_color = encode_output(lit_intensity());
}
