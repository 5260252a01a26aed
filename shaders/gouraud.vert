#version 330 core
// Gouraud shading: the illumination at each vertex with its normal. The
// unclamped intensity is interpolated; only the pixel is clamped. With a
// surface colour (color_frag.glsl), the ambient+diffuse and the specular sums
// are interpolated apart, so the colour multiplies only the first.
// Reads TWO_SIDED (default 0): the vertex is also lit with its normal negated,
// for the back faces, and gouraud.frag picks by the side the pixel shows.
#include "transform.glsl"
#include "illumination.glsl"
#include "color_vert.glsl"
#ifndef TWO_SIDED
#define TWO_SIDED 0
#endif

in vec3 a_pos;
in vec3 a_normal;
#if HAS_COLOR
out vec3 v_diffuse;
out vec3 v_specular;
#if TWO_SIDED
out vec3 v_diffuse_back;
out vec3 v_specular_back;
#endif
#else
out vec3 v_intensity;
#if TWO_SIDED
out vec3 v_intensity_back;
#endif
#endif

void main() {
    gl_Position = project(a_pos);
    pass_color();
#if HAS_COLOR
    vec3 D, S;
    illuminate_parts(scene_position(a_pos), a_normal, D, S);
    v_diffuse = D;
    v_specular = S;
#if TWO_SIDED
    illuminate_parts(scene_position(a_pos), -a_normal, D, S);
    v_diffuse_back = D;
    v_specular_back = S;
#endif
#else
    v_intensity = illuminate(scene_position(a_pos), a_normal);
#if TWO_SIDED
    v_intensity_back = illuminate(scene_position(a_pos), -a_normal);
#endif
#endif
}
