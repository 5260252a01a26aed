#version 330 core
// Flat shading, pass 1: one illumination per facet, at its centroid with its
// geometric normal, captured by transform feedback into v_intensity.
// Nothing is rasterised; pass 2 (flat.vert/flat.frag) looks the result up.
#include "illumination.glsl"

in vec3 a_centroid;
in vec3 a_face_normal;
out vec3 v_intensity;

void main() {
    v_intensity = illuminate(a_centroid, a_face_normal);
}
