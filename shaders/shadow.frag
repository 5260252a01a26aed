#version 330 core
// The shadow pass's depth, linear and in scene units, into the atlas's R32F tile; the depth test keeps the nearest.
// A masked material's holes are discarded as in the picture (alpha_frag.glsl): light passes through them.
#include "color_frag.glsl"
#include "alpha_frag.glsl"

in float v_depth;
layout(location = 0) out vec4 f_depth;

void main() {
    apply_alpha();
    f_depth = vec4(v_depth);
}
