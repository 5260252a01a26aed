"""glTF's material layers under illumination "pbr": KHR_materials_sheen's and KHR_materials_clearcoat's keys, each
picture folded into its factor as its mean (one value a material). ``layer_picture(info, mode)`` gives a
textureInfo's picture as floats in [0, 1], or None. No GL."""

from __future__ import annotations

import numpy as np

from shadeview.core.srgb import decode
from shadeview.io.loaders.gltf.values import number as _number, numbers as _numbers


def sheen_keys(extensions: dict, layer_picture) -> dict:
    """KHR_materials_sheen's sheenColorFactor (default black: no sheen) and sheenRoughnessFactor (default 0),
    each times its picture's mean (sheenColorTexture's RGB, sRGB-decoded; sheenRoughnessTexture's alpha), one
    value a material as the transmission picture's."""
    sheen = extensions.get("KHR_materials_sheen")
    if not isinstance(sheen, dict):
        return {}
    color = np.clip(_numbers(sheen.get("sheenColorFactor"), 3, (0.0, 0.0, 0.0)), 0.0, 1.0)
    rough = min(max(_number(sheen.get("sheenRoughnessFactor"), 0.0), 0.0), 1.0)
    picture = layer_picture(sheen.get("sheenColorTexture"), "RGB")
    if picture is not None:
        color = color * decode(picture).reshape(-1, 3).mean(axis=0)
    picture = layer_picture(sheen.get("sheenRoughnessTexture"), "RGBA")
    if picture is not None:
        rough *= float(picture[..., 3].mean())
    return {"sheen_color": tuple(float(x) for x in color), "sheen_roughness": rough}

def clearcoat_keys(extensions: dict, layer_picture) -> dict:
    """KHR_materials_clearcoat's clearcoatFactor (default 0: no coat) and clearcoatRoughnessFactor (default 0),
    each times its picture's mean (clearcoatTexture's red, clearcoatRoughnessTexture's green; linear), one value
    a material; clearcoatNormalTexture is not read (the coat takes the shading normal)."""
    coat = extensions.get("KHR_materials_clearcoat")
    if not isinstance(coat, dict):
        return {}
    weight = min(max(_number(coat.get("clearcoatFactor"), 0.0), 0.0), 1.0)
    rough = min(max(_number(coat.get("clearcoatRoughnessFactor"), 0.0), 0.0), 1.0)
    picture = layer_picture(coat.get("clearcoatTexture"), "RGB")
    if picture is not None:
        weight *= float(picture[..., 0].mean())
    picture = layer_picture(coat.get("clearcoatRoughnessTexture"), "RGB")
    if picture is not None:
        rough *= float(picture[..., 1].mean())
    return {"clearcoat": weight, "clearcoat_roughness": rough}
