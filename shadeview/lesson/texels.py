"""glTF's material pictures at the point each shading model reads them, for the pixel inspector: the
metallic-roughness and occlusion pictures, under glTF's BRDF and the classic mapping, read on the host as the shaders read them
(material_maps_pars.glsl). No GL."""

from __future__ import annotations

import numpy as np

from shadeview.lesson.givens import _v
from shadeview.model.surface_point import SurfacePoint
from shadeview.model.texture import sample


class TexelMaterial:
    """A pbr material whose metallic, roughness and occlusion a picture gives at the point each shading model
    reads it (one value, or one a corner in Gouraud); the rest is the material's own."""

    def __init__(self, material, **values):
        self._material = material
        self.__dict__.update(values)

    def __getattr__(self, name):
        return getattr(self._material, name)


def classic_keys(base, metallic, roughness) -> dict:
    """The classic mapping of glTF's factors at each texel: kd = b·(1 − m), ks = 0.04·(1 − m) + b·m, and the
    shininess of Blinn's 2/α² − 2 at α = r², a quarter of it, in [1, 10⁴] (loaders/materials.py's pbr_keys,
    its shininess_of), arrays where m and r are."""
    b = np.asarray(base, dtype=np.float64)
    m = np.clip(np.asarray(metallic, dtype=np.float64), 0.0, 1.0)
    r = np.clip(np.asarray(roughness, dtype=np.float64), 0.0, 1.0)
    mm = m[..., None] if m.ndim else m
    return {"kd": b * (1 - mm), "ks": 0.04 * (1 - mm) + b * mm,
            "shininess": np.clip((2.0 / np.maximum(r**4, 1e-8) - 2.0) / 4.0, 1.0, 1e4)}


def texel_materials(obj, point: SurfacePoint, material) -> dict | None:
    """{model: (TexelMaterial, note)} where an object has glTF's metallic-roughness or occlusion picture (under
    glTF's BRDF, or the classic mapping of its factors under phong and blinn):
    read as the shader reads them (material_maps_pars.glsl), bilinearly at level 0 and as stored, at the facet
    centroid's coordinates in flat, at each corner's in Gouraud, at the point's in Phong; else None."""
    maps = getattr(obj, "material_maps", None)
    if not maps or material.unlit:
        return None
    classic = material.illumination != "pbr"
    mesh = obj.mesh
    corners = {}
    for uv_set, uvs in ((0, mesh.uvs), (1, mesh.uvs2)):
        if uvs is not None:
            corners[uv_set] = uvs[point.vertices].astype(np.float64)
    weights = {"flat": np.full(3, 1.0 / 3.0), "gouraud": np.eye(3), "phong": point.barycentric}
    out = {}
    for name, w in weights.items():
        values, said = {}, []
        if maps.metallic_roughness is not None and maps.metallic_roughness.uv_set in corners:
            t = maps.metallic_roughness
            mr = sample(t, w @ corners[t.uv_set], decode=False)
            values["metallic"] = float(material.metallic) * mr[..., 2]
            values["roughness"] = float(material.roughness) * mr[..., 1]
            said.append(f"metallic {_v(values['metallic'], 4)}, roughness {_v(values['roughness'], 4)} (the "
                        "metallic-roughness texel's B and G times the factors)")
            if classic:  # the classic mapping at the texel (loaders/materials.py's pbr_keys, brdf_pars.glsl)
                values.update(classic_keys(material.base_color, values["metallic"], values["roughness"]))
                said.append(f"so kd {_v(values['kd'], 4)}, ks {_v(values['ks'], 4)}, "
                            f"n {_v(values['shininess'], 2)}")
        if maps.occlusion is not None and maps.occlusion.uv_set in corners:
            t = maps.occlusion
            r = sample(t, w @ corners[t.uv_set], decode=False)[..., 0]
            values["occlusion"] = 1.0 + float(maps.occlusion_strength) * (r - 1.0)
            said.append(f"occlusion {_v(values['occlusion'], 4)} of the ambient term")
        where = {"flat": "at the facet centroid's uv", "gouraud": "at each corner's uv",
                 "phong": "at the point's uv"}[name]
        out[name] = (TexelMaterial(material, **values), "material pictures " + where + ", bilinear at level 0: "
                     + "; ".join(said))
    return out
