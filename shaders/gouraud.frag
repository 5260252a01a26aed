#version 330 core
// Gouraud shading: the interpolated vertex intensity, clamped once.
// Differs from flat.frag in the interpolation alone.
#define LIT_INTERPOLATION smooth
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
