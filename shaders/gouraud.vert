#version 330 core
// Gouraud shading: the illumination at each vertex with its normal. The
// unclamped intensity is interpolated; only the pixel is clamped.
#include "transform.glsl"
#include "illumination.glsl"

in vec3 a_pos;
in vec3 a_normal;
out vec3 v_intensity;

void main() {
    gl_Position = project(a_pos);
    v_intensity = illuminate(a_pos, a_normal);
}
