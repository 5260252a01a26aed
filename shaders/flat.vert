#version 330 core
// Flat (Lambert) shading: one illumination per facet, at its centroid with
// its geometric normal. In the flat layout every facet owns its provoking
// (last) vertex, whose attributes are that facet's centroid and normal; a flat
// varying carries the result unchanged across the facet. No vertex normals,
// no interpolation, no per-fragment lookup, and no extra pass per frame.
#include "transform.glsl"
#include "illumination.glsl"

in vec3 a_pos;
in vec3 a_centroid;
in vec3 a_face_normal;
flat out vec3 v_intensity;

void main() {
    gl_Position = project(a_pos);
    v_intensity = illuminate(a_centroid, a_face_normal);
}
