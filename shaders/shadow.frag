#version 330 core
// The shadow pass's depth, linear and in scene units, into the atlas's R32F tile; the depth test keeps the nearest.
in float v_depth;
layout(location = 0) out vec4 f_depth;

void main() {
    f_depth = vec4(v_depth);
}
