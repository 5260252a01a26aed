#version 330 core
// Auxiliary buffers: rgb = unit world normal (the shading normal), a = eye-space depth.
// Reads FACE_NORMALS (default 0), as buffers.vert does.
#ifndef FACE_NORMALS
#define FACE_NORMALS 0
#endif

#if FACE_NORMALS
flat in vec3 v_normal;
#else
in vec3 v_normal;
#endif
in float v_depth;
layout(location = 0) out vec4 f_buffers;

void main() {
    float len = length(v_normal);
    f_buffers = vec4(len > 0.0 ? v_normal / len : vec3(0.0, 0.0, 1.0), v_depth);
}
