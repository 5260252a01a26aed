// The defaults of the surface colour's defines, shared by color_vert.glsl and
// color_frag.glsl: HAS_VERTEX_COLOR and HAS_TEXTURE (both 0), and HAS_COLOR.
#ifndef HAS_VERTEX_COLOR
#define HAS_VERTEX_COLOR 0
#endif
#ifndef HAS_TEXTURE
#define HAS_TEXTURE 0
#endif
#ifndef HAS_COLOR  // included twice where lit_pars.glsl and color_frag.glsl meet
#define HAS_COLOR (HAS_VERTEX_COLOR || HAS_TEXTURE)
#endif
