#version 330 core
// Flat shading, pass 2: each facet has its own provoking (last) vertex, whose
// attribute holds the facet's intensity from face.vert's transform feedback;
// a flat varying carries it unchanged across the facet. No vertex normals,
// no interpolation and no per-fragment lookup.
#include "transform.glsl"

in vec3 a_pos;
in vec3 a_face_intensity;
flat out vec3 v_intensity;

void main() {
    gl_Position = project(a_pos);
    v_intensity = a_face_intensity;
}
