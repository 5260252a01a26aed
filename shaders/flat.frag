#version 330 core
// Flat shading: the facet's intensity from its provoking vertex, clamped once.
// Differs from gouraud.frag in the interpolation alone.
#define LIT_INTERPOLATION flat
#include "output_frag.glsl"
#include "lit_frag.glsl"
#include "alpha_frag.glsl"
#include "transmission_frag.glsl"

void main() {
    apply_alpha();
    f_color = encode_output(lit_intensity());
#if TRANSMISSION && ILLUMINATION == 2
    f_color = transmit(f_color);
#endif
}
