// The surface colour C at a fragment: the vertex colours interpolated
// (perspective-correct), times the diffuse texel; C multiplies the ambient and
// diffuse sums only, whatever the shading model, and is always per pixel.
// The texture is sRGB, so the GL decodes each texel to linear before it
// filters. Reads HAS_VERTEX_COLOR and HAS_TEXTURE (default 0).
// Provides: HAS_COLOR and vec3 surface_color().
#include "color_pars.glsl"

#if HAS_VERTEX_COLOR
in vec3 v_color;
#endif
#if HAS_TEXTURE
in vec2 v_uv;
uniform sampler2D u_texture;
#endif

vec3 surface_color() {
    vec3 C = vec3(1.0);
#if HAS_VERTEX_COLOR
    C *= v_color;
#endif
#if HAS_TEXTURE
    C *= texture(u_texture, v_uv).rgb;
#endif
    return C;
}
