#version 330 core
// Which facet covers each pixel: gl_PrimitiveID + 1 (0 where none), exact as a
// float up to 2^24 facets. Drawn after buffers.vert, only when asked for: the
// tests use it to tell a facet disagreement at an edge from a shading error.
layout(location = 0) out vec4 f_face;

void main() {
    f_face = vec4(float(gl_PrimitiveID + 1), 0.0, 0.0, 0.0);
}
