#version 330 core
// Auxiliary buffers, drawn only when asked for: world-space normal and
// eye-space depth (the distance along the view axis, OpenCV's z).
#include "transform.glsl"

uniform vec4 u_view_z;  // third row of the view matrix, for the relative positions

in vec3 a_pos;
in vec3 a_normal;
out vec3 v_normal;
out float v_depth;

void main() {
    gl_Position = project(a_pos);
    v_normal = a_normal;
    v_depth = -dot(u_view_z, vec4(a_pos, 1.0));
}
