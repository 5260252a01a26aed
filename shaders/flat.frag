#version 330 core
// Flat shading, pass 2: the intensity of facet gl_PrimitiveID, computed by
// face.vert, stored row by row in a float texture.
#include "output.glsl"

uniform sampler2D u_face_intensity;

void main() {
    int width = textureSize(u_face_intensity, 0).x;
    ivec2 texel = ivec2(gl_PrimitiveID % width, gl_PrimitiveID / width);
    f_color = encode_output(texelFetch(u_face_intensity, texel, 0).rgb);
}
