// The surface colour's inputs, handed from each vertex to the fragments.
// Reads HAS_VERTEX_COLOR and HAS_TEXTURE (default 0): an object without
// vertex colours or a texture gets no attribute and no varying for them.
// Provides: void pass_color(), which each program's vertex main calls.
#include "color_pars.glsl"

#if HAS_VERTEX_COLOR
in vec3 a_color;  // linear RGB
out vec3 v_color;
#endif
#if HAS_UV
in vec2 a_uv;
out vec2 v_uv;
#endif

void pass_color() {
#if HAS_VERTEX_COLOR
    v_color = a_color;
#endif
#if HAS_UV
    v_uv = a_uv;
#endif
}
