#version 330 core
// Gouraud shading: the illumination at each vertex with its normal, the
// unclamped intensity interpolated across the facet.
// Differs from flat.vert in the interpolation and the point lit.
#define LIT_INTERPOLATION smooth
#include "transform_vert.glsl"
#include "lit_vert.glsl"
#include "color_vert.glsl"
#include "material_maps_pars.glsl"

in vec3 a_pos;
in vec3 a_normal;

void main() {
    gl_Position = project(a_pos);
    pass_color();
#if MATERIAL_MAPS
    READ_MATERIAL_MAPS(a_uv, a_uv2);  // per vertex: textureLod at the vertex's UV (material_maps_pars.glsl)
#endif
    light_vertex(scene_position(a_pos), model_normal(a_normal));
}
