#version 330 core
// Flat (Lambert) shading: one illumination per facet, at its centroid with
// its geometric normal. In the flat layout every facet owns its provoking
// (last) vertex, whose attributes are that facet's centroid and normal; a flat
// varying carries the result unchanged across the facet. No vertex normals,
// no interpolation, no per-fragment lookup, and no extra pass per frame.
// Reads TWO_SIDED (default 0): the facet is also lit from its back.
#include "transform.glsl"
#include "illumination.glsl"
#ifndef TWO_SIDED
#define TWO_SIDED 0
#endif

in vec3 a_pos;
in vec3 a_centroid;
in vec3 a_face_normal;
flat out vec3 v_intensity;
#if TWO_SIDED
flat out vec3 v_intensity_back;
#endif

void main() {
    gl_Position = project(a_pos);
    v_intensity = illuminate(scene_position(a_centroid), a_face_normal);
#if TWO_SIDED
    v_intensity_back = illuminate(scene_position(a_centroid), -a_face_normal);
#endif
}
