#version 330 core
// Auxiliary buffers: rgb = unit world normal (the shading normal), a = eye-space depth.
// Reads FACE_NORMALS (default 0): flat shading's normal is its facet's, fetched
// by gl_PrimitiveID like flat.frag fetches the facet's intensity.
#ifndef FACE_NORMALS
#define FACE_NORMALS 0
#endif

in vec3 v_normal;
in float v_depth;
layout(location = 0) out vec4 f_buffers;

#if FACE_NORMALS
uniform sampler2D u_face_normal;
#endif

void main() {
#if FACE_NORMALS
    int width = textureSize(u_face_normal, 0).x;
    vec3 n = texelFetch(u_face_normal, ivec2(gl_PrimitiveID % width, gl_PrimitiveID / width), 0).rgb;
#else
    vec3 n = v_normal;
#endif
    float len = length(n);
    f_buffers = vec4(len > 0.0 ? n / len : vec3(0.0, 0.0, 1.0), v_depth);
}
