#version 330 core
// Line overlays (wireframe edges, vertex normals): positions only, drawn a
// hair nearer the eye than the shaded surface so the lines win the depth test.
#include "transform.glsl"

in vec3 a_pos;

void main() {
    vec4 clip = project(a_pos);
    clip.z -= 2e-4 * clip.w;
    gl_Position = clip;
}
