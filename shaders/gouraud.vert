#version 330 core
// Gouraud shading: the illumination at each vertex with its normal. The
// unclamped intensity is interpolated; only the pixel is clamped.
// Reads TWO_SIDED (default 0): the vertex is also lit with its normal negated,
// for the back faces, and gouraud.frag picks by the side the pixel shows.
#include "transform.glsl"
#include "illumination.glsl"
#ifndef TWO_SIDED
#define TWO_SIDED 0
#endif

in vec3 a_pos;
in vec3 a_normal;
out vec3 v_intensity;
#if TWO_SIDED
out vec3 v_intensity_back;
#endif

void main() {
    gl_Position = project(a_pos);
    v_intensity = illuminate(scene_position(a_pos), a_normal);
#if TWO_SIDED
    v_intensity_back = illuminate(scene_position(a_pos), -a_normal);
#endif
}
