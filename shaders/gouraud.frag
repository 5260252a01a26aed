#version 330 core
// Gouraud shading: the interpolated vertex intensity, clamped once.
// Differs from flat.frag in the interpolation alone.
#define LIT_INTERPOLATION smooth
#include "output.glsl"
#include "lit_frag.glsl"

void main() {
    f_color = encode_output(lit_intensity());
}
