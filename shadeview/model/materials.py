"""A surface's material: the classic model's coefficients, emission, sides and opacity; its field table and
the one check every material gets, however it is made. Pure Python and numpy; no GL.
A material also names its illumination model (``ILLUMINATIONS``), the second axis beside the scene's
shading model: the formula, where the shading model says where it is evaluated.

A Material is frozen, so once checked it stays valid: ``material_from_keys`` records the ones it made, and
``checked_material`` passes those through untouched. A file's material is checked where its loader maps it
(``shadeview.io.loaders``), a scene file's where the file is read, and ``Scene`` checks only what has not
been (a Material built in Python, or one ``dataclasses.replace`` made).
"""

from __future__ import annotations

import dataclasses
import functools
import weakref
from dataclasses import dataclass

import numpy as np

from shadeview.core.srgb import decode
from shadeview.model import schema as S

ALPHA_MODES = ("opaque", "mask", "blend")  # glTF's alphaMode, lower case
# The illumination model, the formula a shading model evaluates (README, "Illumination models"):
# "phong" the seed's (R·V), "blinn" Blinn–Phong (N·H, OpenGL's fixed pipeline and three.js's
# MeshPhongMaterial), "pbr" glTF 2.0's metallic-roughness BRDF (its Appendix B).
ILLUMINATIONS = ("phong", "blinn", "pbr")

RGB = tuple[float, float, float]


@dataclass(frozen=True)
class Material:
    ka: RGB = (0.2, 0.2, 0.2)
    kd: RGB = (0.6, 0.6, 0.6)
    ks: RGB = (0.3, 0.3, 0.3)
    shininess: float = 32.0
    # Emission E, added to the lit sum before the one clamp: I = E + C·(ambient + diffuse) + specular.
    # Neither the surface colour nor any light scales it (MTL Ke, glTF emissiveFactor × strength).
    ke: RGB = (0.0, 0.0, 0.0)
    # Unlit (glTF KHR_materials_unlit): I = E + C·kd, no light, ambient or specular term at all.
    unlit: bool = False
    # False: back faces are culled (glTF doubleSided = false); True: lit from both sides; None: the
    # scene's render.two_sided.
    double_sided: bool | None = None
    # How ka, kd, ks and ke are coded: "linear" (glTF factors, scene files) or "srgb" (MTL's colours, as
    # three.js reads them), which a colour-managed scene decodes (``Scene.material_of``).
    color_space: str = "linear"
    # Opacity (glTF alphaMode, alphaCutoff and the base colour's alpha, MTL d and Tr): at a pixel it is
    # alpha × the diffuse texture's alpha (linear). "opaque" ignores it; "mask" discards the pixel where it is
    # below alpha_cutoff and draws the rest opaque; "blend" lays the colour over what is behind with it.
    alpha: float = 1.0
    alpha_mode: str = "opaque"
    alpha_cutoff: float = 0.5
    # The illumination model (ILLUMINATIONS). "phong" and "blinn" read ka, kd, ks and shininess; "pbr" reads
    # base_color (which the surface colour C, the texture and vertex colours, multiplies), metallic,
    # roughness (α = roughness²) and ior (a dielectric's f0 = ((ior − 1)/(ior + 1))², 0.04 at 1.5).
    illumination: str = "phong"
    base_color: RGB = (0.8, 0.8, 0.8)
    metallic: float = 0.0
    roughness: float = 0.5
    ior: float = 1.5
    # KHR_materials_specular's specularFactor and specularColorFactor under "pbr": a dielectric's
    # f0 = min(f0_ior · specular_color, 1) · specular (``specular_f0``); the extension's f90 = specular is not
    # applied (the BRDF's Fresnel keeps f90 = 1).
    specular: float = 1.0
    specular_color: RGB = (1.0, 1.0, 1.0)
    # Thin glass under "pbr" (KHR_materials_transmission and _volume, approximately: README, "Glass"): the
    # fraction t of the light that passes through the surface's diffuse part, and the tint
    # T = attenuation_color^(thickness/attenuation_distance) (Beer–Lambert; distance 0 is glTF's infinity, no
    # tint) of what is seen through it. No refraction, no rough transmission: what is behind shows unbent.
    # An object's MaterialMaps.transmission and .thickness pictures multiply t and the thickness per texel.
    transmission: float = 0.0
    attenuation_color: RGB = (1.0, 1.0, 1.0)
    attenuation_distance: float = 0.0
    thickness: float = 0.0
    # KHR_materials_sheen under "pbr": a sheen layer over the base (the Charlie lobe, its albedo scaling of the
    # base; README, "Illumination models"), of colour sheen_color (linear, whatever color_space says; (0, 0, 0)
    # is no sheen) and sheen_roughness (α = sheen_roughness²).
    sheen_color: RGB = (0.0, 0.0, 0.0)
    sheen_roughness: float = 0.0
    # KHR_materials_clearcoat under "pbr": a clear coat over the base and its sheen, of weight clearcoat (0: none)
    # and roughness clearcoat_roughness (α = clearcoat_roughness²), its f0 0.04 (ior 1.5), its normal the
    # shading normal.
    clearcoat: float = 0.0
    clearcoat_roughness: float = 0.0


# The fields every material's values are checked against, built in Python or read from a file.
MATERIAL_FIELDS = {
    "ka": (S.rgb(1.0), Material.ka),
    "kd": (S.rgb(1.0), Material.kd),
    "ks": (S.rgb(1.0), Material.ks),
    "shininess": (S.number(0.0), Material.shininess),
    "ke": (S.rgb(), Material.ke),
    "unlit": (S.boolean, Material.unlit),
    "double_sided": (S.optional(S.boolean), Material.double_sided),
    "color_space": (S.choice("linear", "srgb"), Material.color_space),
    "alpha": (S.number(0.0, 1.0), Material.alpha),
    "alpha_mode": (S.choice(*ALPHA_MODES), Material.alpha_mode),
    "alpha_cutoff": (S.number(0.0), Material.alpha_cutoff),  # above 1 every pixel is discarded
    "illumination": (S.choice(*ILLUMINATIONS), Material.illumination),
    "base_color": (S.rgb(1.0), Material.base_color),
    "metallic": (S.number(0.0, 1.0), Material.metallic),
    "roughness": (S.number(0.0, 1.0), Material.roughness),
    "ior": (S.number(1.0), Material.ior),
    "specular": (S.number(0.0, 1.0), Material.specular),
    "specular_color": (S.rgb(), Material.specular_color),
    "transmission": (S.number(0.0, 1.0), Material.transmission),
    "attenuation_color": (S.rgb(1.0), Material.attenuation_color),
    "attenuation_distance": (S.number(0.0), Material.attenuation_distance),
    "thickness": (S.number(0.0), Material.thickness),
    "sheen_color": (S.rgb(1.0), Material.sheen_color),
    "sheen_roughness": (S.number(0.0, 1.0), Material.sheen_roughness),
    "clearcoat": (S.number(0.0, 1.0), Material.clearcoat),
    "clearcoat_roughness": (S.number(0.0, 1.0), Material.clearcoat_roughness),
}

_CHECKED: "weakref.WeakValueDictionary[int, Material]" = weakref.WeakValueDictionary()


def material_from_keys(keys: dict, where: str = "material") -> Material:
    """A Material of ``keys`` (Material's defaults for the fields they leave out), checked against
    MATERIAL_FIELDS and recorded as checked; a value out of its range raises ``schema.Invalid`` naming it."""
    material = Material(**S.check_table(keys, MATERIAL_FIELDS, where))
    _CHECKED[id(material)] = material
    return material


# The keys each model reads (emission ke, unlit, sides and opacity are every model's).
MODEL_KEYS = {"phong": ("ka", "kd", "ks", "shininess"), "blinn": ("ka", "kd", "ks", "shininess"),
              "pbr": ("base_color", "metallic", "roughness", "ior", "specular", "specular_color", "transmission",
                      "attenuation_color", "attenuation_distance", "thickness", "sheen_color", "sheen_roughness",
                      "clearcoat", "clearcoat_roughness")}


def check_model_keys(keys: dict, where: str = "material") -> None:
    """A table that names its ``illumination`` sets no key only another model reads: ``pbr`` with ``kd``, or
    ``phong`` with ``metallic``, is refused in one line naming the key, not silently ignored."""
    model = keys.get("illumination") if isinstance(keys, dict) else None
    if model not in MODEL_KEYS:
        return  # absent (the file's or the default model), or a value check_table refuses by name
    for key in keys:
        if any(key in read for read in MODEL_KEYS.values()) and key not in MODEL_KEYS[model]:
            raise S.Invalid(f"{where}.{key}", f"not read by illumination {model!r}, which reads "
                                              f"{', '.join(MODEL_KEYS[model])}")


def checked_material(material: Material, where: str = "material") -> Material:
    """``material`` itself where ``material_from_keys`` made it (frozen, it is as it was checked), else a
    checked copy of its fields (``schema.Invalid`` naming the first one out of range)."""
    if _CHECKED.get(id(material)) is material:
        return material
    return material_from_keys(dataclasses.asdict(material), where)


@functools.lru_cache(maxsize=256)
def linear_material(m: Material) -> Material:
    """An sRGB-coded material with its five colours decoded (the sRGB standard's curve): cached, so a
    frame's groups see one equal material and the decode runs once a material."""
    rgb = {k: tuple(float(v) for v in decode(np.asarray(getattr(m, k), dtype=np.float64)))
           for k in ("ka", "kd", "ks", "ke", "base_color")}
    return dataclasses.replace(m, color_space="linear", **rgb)


def dielectric_f0(ior: float) -> float:
    """A dielectric's reflectance at normal incidence, ((ior − 1)/(ior + 1))² (glTF's KHR_materials_ior)."""
    return ((ior - 1.0) / (ior + 1.0)) ** 2


def specular_f0(m: Material) -> np.ndarray:
    """A dielectric's f0 (3,) under "pbr": its ior's, scaled by KHR_materials_specular's colour (the product
    clipped at 1) and factor, as the extension defines it."""
    color = np.asarray(m.specular_color, dtype=np.float64)
    return np.minimum(dielectric_f0(float(m.ior)) * color, 1.0) * float(m.specular)
def has_sheen(m: Material) -> bool:
    """A lit ``pbr`` material with a sheen layer (KHR_materials_sheen: a sheen colour of 0 disables it)."""
    return m.illumination == "pbr" and not m.unlit and any(c > 0.0 for c in m.sheen_color)


def has_clearcoat(m: Material) -> bool:
    """A lit ``pbr`` material with a clear coat (KHR_materials_clearcoat: a factor of 0 disables it)."""
    return m.illumination == "pbr" and not m.unlit and m.clearcoat > 0.0


def transmits(m: Material) -> bool:
    """Thin glass: a lit ``pbr`` material with transmission > 0 (drawn blended, after the opaque objects)."""
    return m.illumination == "pbr" and not m.unlit and m.transmission > 0.0


def volume_tint(m: Material) -> tuple[float, float, float]:
    """T = attenuation_color^(thickness/attenuation_distance) per channel (Beer–Lambert, KHR_materials_volume);
    1 where the distance is 0 (glTF's infinity) or the thickness 0 (a thin wall)."""
    if m.attenuation_distance <= 0.0 or m.thickness <= 0.0:
        return (1.0, 1.0, 1.0)
    return tuple(float(c) ** (m.thickness / m.attenuation_distance) for c in m.attenuation_color)
