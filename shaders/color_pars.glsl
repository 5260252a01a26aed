// The defaults of the surface colour's defines, shared by color_vert.glsl and
// color_frag.glsl: HAS_VERTEX_COLOR, HAS_TEXTURE, HAS_NORMAL_MAP and
// HAS_EMISSION_MAP (all 0), TEXTURE_UV2 and EMISSION_MAP_UV2 (0: the picture
// reads the first texture coordinates; 1: the second, a_uv2), HAS_COLOR,
// HAS_UV (some picture reads the texture coordinates) and HAS_UV2 (some
// picture reads the second set). The normal map always reads the first set,
// which its tangents follow.
#pragma once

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
#ifndef TEXTURE_UV2
#define TEXTURE_UV2 0
#endif
#ifndef EMISSION_MAP_UV2
#define EMISSION_MAP_UV2 0
#endif
// glTF's material pictures read per texel (material_maps_pars.glsl), and whether each reads a_uv2.
#ifndef HAS_MR_MAP
#define HAS_MR_MAP 0
#endif
#ifndef HAS_OCCLUSION_MAP
#define HAS_OCCLUSION_MAP 0
#endif
#ifndef MR_MAP_UV2
#define MR_MAP_UV2 0
#endif
#ifndef OCCLUSION_MAP_UV2
#define OCCLUSION_MAP_UV2 0
#endif
// Thin glass's pictures (set only with TRANSMISSION): the transmissionTexture and the thicknessTexture.
#ifndef HAS_TRANSMISSION_MAP
#define HAS_TRANSMISSION_MAP 0
#endif
#ifndef HAS_THICKNESS_MAP
#define HAS_THICKNESS_MAP 0
#endif
#ifndef TRANSMISSION_MAP_UV2
#define TRANSMISSION_MAP_UV2 0
#endif
#ifndef THICKNESS_MAP_UV2
#define THICKNESS_MAP_UV2 0
#endif
#define HAS_COLOR (HAS_VERTEX_COLOR || HAS_TEXTURE)
#define HAS_UV (HAS_TEXTURE || HAS_NORMAL_MAP || HAS_EMISSION_MAP || HAS_MR_MAP || HAS_OCCLUSION_MAP || \
                HAS_TRANSMISSION_MAP || HAS_THICKNESS_MAP)
#define HAS_UV2 ((HAS_TEXTURE && TEXTURE_UV2) || (HAS_EMISSION_MAP && EMISSION_MAP_UV2) || \
                 (HAS_MR_MAP && MR_MAP_UV2) || (HAS_OCCLUSION_MAP && OCCLUSION_MAP_UV2) || \
                 (HAS_TRANSMISSION_MAP && TRANSMISSION_MAP_UV2) || (HAS_THICKNESS_MAP && THICKNESS_MAP_UV2))
