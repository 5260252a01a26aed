// The defaults of the surface colour's defines, shared by color_vert.glsl and
// color_frag.glsl: HAS_VERTEX_COLOR, HAS_TEXTURE, HAS_NORMAL_MAP and
// HAS_EMISSION_MAP (all 0), HAS_COLOR, and HAS_UV (some picture reads the
// texture coordinates).
#ifndef HAS_VERTEX_COLOR
#define HAS_VERTEX_COLOR 0
#endif
#ifndef HAS_TEXTURE
#define HAS_TEXTURE 0
#endif
#ifndef HAS_NORMAL_MAP
#define HAS_NORMAL_MAP 0
#endif
#ifndef HAS_EMISSION_MAP
#define HAS_EMISSION_MAP 0
#endif
#ifndef HAS_COLOR  // included twice where lit_pars.glsl and color_frag.glsl meet
#define HAS_COLOR (HAS_VERTEX_COLOR || HAS_TEXTURE)
#define HAS_UV (HAS_TEXTURE || HAS_NORMAL_MAP || HAS_EMISSION_MAP)
#endif
