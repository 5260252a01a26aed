// The material's alpha mode at a fragment. Opacity = u_alpha times the diffuse
// texel's alpha, which is linear (an sRGB texture decodes its RGB alone).
// Reads ALPHA_MASK and ALPHA_BLEND (default 0: opaque, and this file adds
// nothing) and HAS_TEXTURE_ALPHA (0); the texel is color_frag.glsl's.
// Provides: void apply_alpha(), the first statement of every fragment main
// that draws a surface (the lit programs, the buffers and the facet indices):
// - MASK discards the fragment where opacity < u_alpha_cutoff (the
//   reference's comparison), so the picture and every buffer show the hole;
// - BLEND hands the opacity to the blender as the second colour of a
//   dual-source blend (f_opacity, index 1), so f_color's alpha keeps its
//   meaning, coverage (1) or the non-finite flag (2): the renderer blends RGB
//   by SRC1_ALPHA, ONE_MINUS_SRC1_ALPHA and alpha by MAX (renderer.py).
#pragma once
#include "color_frag.glsl"

#ifndef ALPHA_MASK
#define ALPHA_MASK 0
#endif
#ifndef ALPHA_BLEND
#define ALPHA_BLEND 0
#endif
#ifndef HAS_TEXTURE_ALPHA
#define HAS_TEXTURE_ALPHA 0
#endif

#if ALPHA_MASK || ALPHA_BLEND
uniform float u_alpha;

float opacity() {
#if HAS_TEXTURE_ALPHA
    return u_alpha * diffuse_texel().a;
#else
    return u_alpha;
#endif
}
#endif
#if ALPHA_MASK
uniform float u_alpha_cutoff;
#endif
#ifndef TRANSMISSION
#define TRANSMISSION 0
#endif
#if ALPHA_BLEND || TRANSMISSION
layout(location = 0, index = 1) out vec4 f_opacity;  // thin glass writes its own (transmission_frag.glsl)
#endif

void apply_alpha() {
#if ALPHA_MASK
    if (opacity() < u_alpha_cutoff) discard;
#endif
#if ALPHA_BLEND && !TRANSMISSION
    f_opacity = vec4(opacity());
#endif
}
