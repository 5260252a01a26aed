#version 330 core
// Flat shading: one illumination per facet, at its centroid with its
// geometric normal. In the flat layout every facet owns its provoking (last)
// vertex, whose attributes are that facet's centroid and normal; a flat
// varying carries the result unchanged across the facet. No vertex normals,
// no interpolation, no per-fragment lookup, and no extra pass per frame. A
// surface colour (color_frag.glsl) still varies per pixel.
// Differs from gouraud.vert in the interpolation and the point lit.
#define LIT_INTERPOLATION flat
#include "transform_vert.glsl"
#include "lit_vert.glsl"
#include "color_vert.glsl"
#include "material_maps_pars.glsl"

in vec3 a_pos;
in vec3 a_centroid;
in vec3 a_face_normal;
#if MATERIAL_MAPS
in vec2 a_centroid_uv;  // the facet centroid's texture coordinates, where its material pictures are read
#if HAS_UV2
in vec2 a_centroid_uv2;
#endif
#endif

void main() {
    gl_Position = project(a_pos);
    pass_color();
#if MATERIAL_MAPS
    READ_MATERIAL_MAPS(a_centroid_uv, a_centroid_uv2);  // textureLod at the centroid's UV
#endif
    light_vertex(scene_position(a_centroid), model_normal(a_face_normal));
}
