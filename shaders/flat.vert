#version 330 core
// Flat shading: one illumination per facet, at its centroid with its
// geometric normal. In the flat layout every facet owns its provoking (last)
// vertex, whose attributes are that facet's centroid and normal; a flat
// varying carries the result unchanged across the facet. No vertex normals,
// no interpolation, no per-fragment lookup, and no extra pass per frame. A
// surface colour (color_frag.glsl) still varies per pixel: the facet then
// carries its ambient+diffuse and specular sums apart.
// Reads TWO_SIDED (default 0): the facet is also lit from its back.
#include "transform.glsl"
#include "illumination.glsl"
#include "color_vert.glsl"
#ifndef TWO_SIDED
#define TWO_SIDED 0
#endif

in vec3 a_pos;
in vec3 a_centroid;
in vec3 a_face_normal;
#if HAS_COLOR
flat out vec3 v_diffuse;
flat out vec3 v_specular;
#if TWO_SIDED
flat out vec3 v_diffuse_back;
flat out vec3 v_specular_back;
#endif
#else
flat out vec3 v_intensity;
#if TWO_SIDED
flat out vec3 v_intensity_back;
#endif
#endif

void main() {
    gl_Position = project(a_pos);
    pass_color();
#if HAS_COLOR
    vec3 D, S;
    illuminate_parts(scene_position(a_centroid), a_face_normal, D, S);
    v_diffuse = D;
    v_specular = S;
#if TWO_SIDED
    illuminate_parts(scene_position(a_centroid), -a_face_normal, D, S);
    v_diffuse_back = D;
    v_specular_back = S;
#endif
#else
    v_intensity = illuminate(scene_position(a_centroid), a_face_normal);
#if TWO_SIDED
    v_intensity_back = illuminate(scene_position(a_centroid), -a_face_normal);
#endif
#endif
}
