#version 330 core
// Flat shading, pass 2: positions only; the facet's intensity is fetched per
// fragment by gl_PrimitiveID, so no vertex normals and no varyings are needed.
#include "transform.glsl"

in vec3 a_pos;

void main() {
    gl_Position = project(a_pos);
}
