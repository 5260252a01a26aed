"""A glTF material in the classic model's keys (README's mapping table) and glTF's BRDF's, with the picture, wrap modes
and texture coordinates of its base colour texture and its other pictures. A specular-glossiness material's
pictures are converted to metallic-roughness for pbr (``specgloss``), its diffuse picture kept for phong. No GL,
no trimesh.

The numbers are those ``materials.pbr_keys`` gave trimesh's reading of the
same file, the base colour factor kept in 8 bits as trimesh kept it, so a file
shades as it did before the loader read glTF itself. ``KHR_texture_transform``
is a 2D affine map of the UV set, so it is applied here, exactly, once per
file rather than once per fragment.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from PIL import UnidentifiedImageError

from shadeview.core.errors import MeshError, warn
from shadeview.model.texture import MaterialMaps, Texture, open_picture_file
from shadeview.io.loaders.gltf.buffers import Buffers, MissingFile
from shadeview.io.loaders.gltf.document import GLTF_WRAPS
from shadeview.io.loaders.gltf.layers import clearcoat_keys, sheen_keys
from shadeview.io.loaders.gltf.values import number as _number, numbers as _numbers
from shadeview.io.loaders.gltf.specgloss import converted_pictures, picture_means, to_metal_rough
from shadeview.io.loaders.materials import TextureHint, pbr_keys, shininess_of, texture_of
from shadeview.io.loaders.records import PLAIN, Appearance, appearance_of


def transformed_uvs(uv: np.ndarray, transform: dict) -> np.ndarray:
    """KHR_texture_transform on a UV set in glTF's orientation (v down): uv' = T·R·S·uv, with
    R = [[cos r, sin r], [−sin r, cos r]] as the extension writes it."""
    ox, oy = _numbers(transform.get("offset"), 2, (0.0, 0.0))
    sx, sy = _numbers(transform.get("scale"), 2, (1.0, 1.0))
    r = _number(transform.get("rotation"), 0.0)
    c, s = math.cos(r), math.sin(r)
    u, v = uv[:, 0] * sx, uv[:, 1] * sy
    return np.stack([c * u + s * v + ox, -s * u + c * v + oy], axis=1)


def to_bottom_up(uv: np.ndarray) -> np.ndarray:
    """glTF's v runs down the picture; a Mesh's v = 0 is the picture's bottom row."""
    return np.stack([uv[:, 0], 1.0 - uv[:, 1]], axis=1)


def _specular_glossiness(mat: dict) -> dict | None:
    """The material's KHR_materials_pbrSpecularGlossiness, which replaces its metallic-roughness, or None."""
    gloss = (mat.get("extensions") if isinstance(mat.get("extensions"), dict) else {}).get(
        "KHR_materials_pbrSpecularGlossiness")
    return gloss if isinstance(gloss, dict) else None


def specular_glossiness_keys(gloss: dict) -> dict:
    """KHR_materials_pbrSpecularGlossiness in the classic model's keys: the diffuse factor d as a base colour
    with metalness 0 (kd = ka = d), the specular factor as ks, the glossiness g as a roughness 1 − g."""
    diffuse = np.clip(_numbers(gloss.get("diffuseFactor"), 4, (1.0, 1.0, 1.0, 1.0))[:3], 0.0, 1.0)
    specular = np.clip(_numbers(gloss.get("specularFactor"), 3, (1.0, 1.0, 1.0)), 0.0, 1.0)
    return {"kd": tuple(float(x) for x in diffuse), "ka": tuple(float(x) for x in diffuse),
            "ks": tuple(float(x) for x in specular),
            "shininess": shininess_of(1.0 - _number(gloss.get("glossinessFactor"), 1.0))}


def _gloss_factors(gloss: dict) -> tuple[np.ndarray, np.ndarray, float]:
    """(diffuse (3,), specular (3,), glossiness) factors of a KHR_materials_pbrSpecularGlossiness, in [0, 1]."""
    return (np.clip(_numbers(gloss.get("diffuseFactor"), 4, (1.0, 1.0, 1.0, 1.0))[:3], 0.0, 1.0),
            np.clip(_numbers(gloss.get("specularFactor"), 3, (1.0, 1.0, 1.0)), 0.0, 1.0),
            min(max(_number(gloss.get("glossinessFactor"), 1.0), 0.0), 1.0))


def tex_coord(info: dict, transform: dict) -> int:
    """The TEXCOORD_n set a texture reads: its ``texCoord``, which its transform may override."""
    n = transform.get("texCoord", info.get("texCoord", 0))
    return n if isinstance(n, int) and not isinstance(n, bool) else 0


def alpha_keys(mat: dict, pbr: dict, where: str) -> dict:
    """alphaMode (default OPAQUE), alphaCutoff (default 0.5) and the base colour factor's alpha (default 1,
    clipped to [0, 1] like its colour); a mode or cut-off that is not glTF's is an error naming it."""
    mode = mat.get("alphaMode", "OPAQUE")
    if mode not in ("OPAQUE", "MASK", "BLEND"):
        raise MeshError(f"{where}.alphaMode: expected OPAQUE, MASK or BLEND, got {mode!r}")
    cutoff = mat.get("alphaCutoff", 0.5)
    if not (isinstance(cutoff, (int, float)) and not isinstance(cutoff, bool) and math.isfinite(cutoff)
            and cutoff >= 0):
        raise MeshError(f"{where}.alphaCutoff: expected a number >= 0, got {cutoff!r}")
    alpha = float(np.clip(_numbers(pbr.get("baseColorFactor"), 4, (1.0, 1.0, 1.0, 1.0))[3], 0.0, 1.0))
    return {"alpha_mode": mode.lower(), "alpha_cutoff": float(cutoff), "alpha": alpha}


def converted_keys(gloss: dict) -> dict:
    """illumination "pbr" with the base colour, metallic and roughness that the specular-glossiness factors
    convert to (``specgloss.to_metal_rough``), ior 1.5 (the conversion's f0 = 0.04)."""
    base, metal, rough = to_metal_rough(*_gloss_factors(gloss))
    return {"illumination": "pbr", "base_color": tuple(float(x) for x in base), "metallic": float(metal),
            "roughness": float(rough), "ior": 1.5}


class GltfMaterials:
    """The file's materials and pictures, each read once however many parts use them."""

    def __init__(self, buffers: Buffers):
        self.buffers, self.src = buffers, buffers.src
        self._pictures: dict[int, object] = {}
        self._textures: dict[int, object] = {}
        self._warned_glass = False  # the glass warning, once a file

    def part_appearance(self, prim: dict, uv_sets: dict[int, np.ndarray]) -> tuple[Appearance, object, object]:
        """(appearance, uvs or None, uvs2 or None) of one primitive, both sets bottom-up (``to_bottom_up``).
        Each picture reads its own set, moved by its own transform; a mesh carries two:
        ``uvs``, the normal map's (which its tangents follow), else the base colour's, else the emission map's,
        else TEXCOORD_0 (kept for a texture the scene may put on it); and ``uvs2``, the one other set that the
        base colour or emission map reads (their ``uv_set`` 1). A picture on a third set is left out with a
        warning."""
        uvs = uv_sets.get(0)
        if "material" not in prim:
            return PLAIN, None if uvs is None else to_bottom_up(uvs), None
        index = prim["material"]
        mat = self.buffers.item("materials", index, "a primitive")
        pbr = mat.get("pbrMetallicRoughness") if isinstance(mat.get("pbrMetallicRoughness"), dict) else {}
        keys = self.material_keys(mat, pbr, index)
        gloss = _specular_glossiness(mat)
        info = gloss.get("diffuseTexture") if gloss is not None else pbr.get("baseColorTexture")
        texture = colour_uvs = None
        if isinstance(info, dict) and "index" in info:
            colour_uvs = self._uvs_of(info, uv_sets)
            if colour_uvs is not None:
                texture = self._texture(info["index"], index)
        normal = self._normal_map(mat, index, uv_sets)
        glow = self._emission_map(mat, index, uv_sets, keys)
        occlusion = mat.get("occlusionTexture")
        packed = self._data_map(pbr.get("metallicRoughnessTexture"), index, uv_sets) if gloss is None else None
        diffuse = texture
        if gloss is not None:  # pbr's pictures, converted per texel; phong and blinn read the diffuse one
            texture, colour_uvs, packed = self._converted(gloss, index, uv_sets, texture, colour_uvs, keys)
        read = [(normal[0], normal[2]) if normal is not None else None, (texture, colour_uvs) if texture is not None else None,
                glow, packed, self._data_map(occlusion, index, uv_sets)]
        read += self._glass_maps(mat, index, uv_sets)  # thin glass's transmission and thickness pictures
        sets = [picture_uvs for picture_uvs in read if picture_uvs is not None]
        uvs = sets[0][1] if sets else uvs
        uvs2, placed = None, []
        for what, entry in zip(("normalTexture", "base colour texture", "emissiveTexture", "metallicRoughnessTexture",
                                "occlusionTexture", "transmissionTexture", "thicknessTexture"), read):
            if entry is None:
                placed.append(None)
            elif np.array_equal(entry[1], uvs):
                placed.append(entry[0])
            elif uvs2 is None or np.array_equal(entry[1], uvs2):
                uvs2 = entry[1]
                placed.append(dataclasses.replace(entry[0], uv_set=1))
            else:
                warn(f"{self.src}: materials[{index}]'s {what} reads a third set of texture coordinates (a mesh "
                     "carries two); it is left out")
                if what == "emissiveTexture":
                    keys["ke"] = (0.0, 0.0, 0.0)
                placed.append(None)
        strength = _number(occlusion.get("strength"), 1.0) if isinstance(occlusion, dict) else 1.0
        textures = None
        if gloss is not None and placed[1] is not None:
            textures = (None if diffuse is None else dataclasses.replace(diffuse, uv_set=placed[1].uv_set), placed[1])
        maps = MaterialMaps(placed[3], placed[4], min(max(strength, 0.0), 1.0), transmission=placed[5],
                            thickness=placed[6], textures=textures)
        look = appearance_of(keys, self.src, f"materials[{index}]", texture=placed[1], normal_map=placed[0],
                             normal_scale=1.0 if normal is None else normal[1], emission_map=placed[2],
                             material_maps=maps if maps else None)
        return look, None if uvs is None else to_bottom_up(uvs), None if uvs2 is None else to_bottom_up(uvs2)

    def _converted(self, gloss: dict, index: int, uv_sets: dict[int, np.ndarray], diffuse, diffuse_uvs, keys: dict):
        """(base colour Texture, its uvs, (metallic-roughness Texture, its uvs)) that a specular-glossiness
        material's pictures convert to per texel (``specgloss.converted_pictures``), the factors folded in
        (``keys``' base colour, metallic and roughness then 1); (None, None, None) without pictures (the
        factors alone, converted in ``material_keys``). A specularGlossinessTexture that reads other UVs
        than the diffuseTexture is read as its mean, with a warning."""
        info = gloss.get("specularGlossinessTexture")
        specular = specular_uvs = None
        if isinstance(info, dict) and "index" in info:
            specular_uvs = self._uvs_of(info, uv_sets)
            specular = None if specular_uvs is None else self._texture(info["index"], index)
        if diffuse is None and specular is None:
            return None, None, None
        d, s, g = _gloss_factors(gloss)
        if diffuse is not None and specular is not None and not np.array_equal(diffuse_uvs, specular_uvs):
            warn(f"{self.src}: materials[{index}]'s specularGlossinessTexture reads other texture coordinates than "
                 "its diffuseTexture; it is read as its mean colour and glossiness under illumination pbr")
            mean, gloss_mean = picture_means(specular.image, specular.alpha)
            s, g, specular = s * mean, g * gloss_mean, None
        base, alpha, mr = converted_pictures(
            d, s, g, diffuse=None if diffuse is None else diffuse.image,
            diffuse_alpha=None if diffuse is None else diffuse.alpha,
            specular=None if specular is None else specular.image, glossiness=None if specular is None else specular.alpha)
        shown = diffuse if diffuse is not None else specular
        uvs = diffuse_uvs if diffuse is not None else specular_uvs
        keys.update(base_color=(1.0, 1.0, 1.0), metallic=1.0, roughness=1.0)
        colour = Texture(base, shown.wrap_u, shown.wrap_v, source=f"{self.src} (materials[{index}], converted from "
                         "specular-glossiness)", alpha=alpha)
        packed = self._as_data(dataclasses.replace(colour, image=mr, alpha=None), index)
        return colour, uvs, (packed, uvs)

    def _emission_map(self, mat: dict, index: int, uv_sets: dict[int, np.ndarray], keys: dict):
        """(emission map, its uvs) of the material's emissiveTexture, or None (no emission, no picture, or
        no such set: then the factor alone)."""
        info = mat.get("emissiveTexture")
        if not isinstance(info, dict) or "index" not in info or not any(keys.get("ke", (0.0, 0.0, 0.0))):
            return None
        picture = self._texture(info["index"], index)
        if picture is None:  # missing: the warning is the picture's; glowing everywhere would be worse
            keys["ke"] = (0.0, 0.0, 0.0)
            return None
        uvs = self._uvs_of(info, uv_sets)
        return None if uvs is None else (picture, uvs)

    def _data_map(self, info, index: int, uv_sets: dict[int, np.ndarray]):
        """(picture, its uvs) of a material picture read as data per texel (metallicRoughnessTexture,
        occlusionTexture), or None (``_as_data``)."""
        if not isinstance(info, dict) or "index" not in info:
            return None
        uvs = self._uvs_of(info, uv_sets)
        picture = None if uvs is None else self._texture(info["index"], index)
        return None if picture is None else (self._as_data(picture, index), uvs)

    def _as_data(self, picture, index: int):
        """A picture read as data: moderngl wraps by repeat or clamp alone, and such pictures are not folded
        in the shader as the base colour is, so a mirrored repeat is read as a repeat, with a warning."""
        if "mirror" in (picture.wrap_u, picture.wrap_v):
            warn(f"{self.src}: materials[{index}]: a metallic-roughness or occlusion picture that wraps by "
                 "mirrored repeat is read as a repeat")
            picture = dataclasses.replace(picture, wrap_u=picture.wrap_u.replace("mirror", "repeat"),
                                          wrap_v=picture.wrap_v.replace("mirror", "repeat"))
        return picture

    def _uvs_of(self, info: dict, uv_sets: dict[int, np.ndarray]):
        """The UVs a texture reads (its set, moved by its KHR_texture_transform), or None where the set is absent."""
        transform = (info.get("extensions") or {}).get("KHR_texture_transform")
        transform = transform if isinstance(transform, dict) else {}
        chosen = uv_sets.get(tex_coord(info, transform))
        if chosen is None:
            return None
        return transformed_uvs(chosen, transform) if transform else chosen

    def _normal_map(self, mat: dict, index: int, uv_sets: dict[int, np.ndarray]):
        """(normal map, scale, its uvs) of the material's normalTexture, or None."""
        info = mat.get("normalTexture")
        if not isinstance(info, dict) or "index" not in info:
            return None
        uvs = self._uvs_of(info, uv_sets)
        if uvs is None:
            return None
        picture = self._texture(info["index"], index)
        return None if picture is None else (picture, _number(info.get("scale"), 1.0), uvs)

    def material_keys(self, mat: dict, pbr: dict, index: int = 0) -> dict:
        """The Material keys of a glTF material (README's mapping table)."""
        gloss = _specular_glossiness(mat)
        keys = self._metallic_roughness_keys(pbr) if gloss is None else specular_glossiness_keys(gloss)
        extensions = mat.get("extensions") if isinstance(mat.get("extensions"), dict) else {}
        # glTF's own BRDF; the classic keys stay beside it, for illumination = "phong". A specular-glossiness
        # material's factors are converted to metallic-roughness (part_appearance converts its pictures).
        keys.update(self._brdf_keys(pbr, extensions) if gloss is None else {**converted_keys(gloss),
                                                                                          **self._glass_keys(extensions)})
        strength = (extensions.get("KHR_materials_emissive_strength") or {})
        strength = _number(strength.get("emissiveStrength"), 1.0) if isinstance(strength, dict) else 1.0
        emissive = np.clip(_numbers(mat.get("emissiveFactor"), 3, (0.0, 0.0, 0.0)), 0.0, None)
        keys["ke"] = tuple(float(x) for x in emissive * max(strength, 0.0))
        keys["unlit"] = "KHR_materials_unlit" in extensions
        if keys["unlit"]:  # the base colour alone, whatever the metalness says: I = E + C·kd with kd = b
            keys["kd"] = keys["ka"]
        keys["double_sided"] = bool(mat.get("doubleSided", False))  # glTF's default is one-sided
        base = pbr if gloss is None else {"baseColorFactor": gloss.get("diffuseFactor")}
        keys.update(alpha_keys(mat, base, f"{self.src}: materials[{index}]"))
        return keys

    def _brdf_keys(self, pbr: dict, extensions: dict) -> dict:
        """illumination "pbr" with the base colour, metallic and roughness factors and KHR_materials_ior's ior
        (1.5 where absent, or outside [1, ∞): ior 0, glTF's f0 = 1, is not kept). A metallicRoughnessTexture
        is not folded in here: it is read per texel (MaterialMaps), the factors multiplying it."""
        base = np.round(np.clip(_numbers(pbr.get("baseColorFactor"), 4, (1.0, 1.0, 1.0, 1.0))[:3], 0, 1) * 255) / 255
        metal = _number(pbr.get("metallicFactor"), 1.0)
        rough = _number(pbr.get("roughnessFactor"), 1.0)
        ior = (extensions.get("KHR_materials_ior") or {})
        ior = _number(ior.get("ior"), 1.5) if isinstance(ior, dict) else 1.5
        keys = {"illumination": "pbr", "base_color": tuple(float(x) for x in base),
                "metallic": min(max(metal, 0.0), 1.0), "roughness": min(max(rough, 0.0), 1.0),
                "ior": ior if ior >= 1.0 else 1.5, **self._glass_keys(extensions)}
        specular = extensions.get("KHR_materials_specular")
        if isinstance(specular, dict):  # f0 = min(f0_ior · colour, 1) · factor (materials.specular_f0)
            keys["specular"] = min(max(_number(specular.get("specularFactor"), 1.0), 0.0), 1.0)
            color = np.clip(_numbers(specular.get("specularColorFactor"), 3, (1.0, 1.0, 1.0)), 0.0, None)
            keys["specular_color"] = tuple(float(x) for x in color)
        keys.update(sheen_keys(extensions, self._layer_picture))
        keys.update(clearcoat_keys(extensions, self._layer_picture))
        return keys

    def _glass_keys(self, extensions: dict) -> dict:
        """KHR_materials_transmission's factor and KHR_materials_volume's attenuation colour, distance (absent,
        glTF's infinity: 0) and thickness factor: thin glass, approximately (docs, "Glass"). Their pictures, the
        transmissionTexture and the thicknessTexture, are not folded in here: they are read per texel
        (MaterialMaps, ``_glass_maps``), the factors multiplying them. Without the transmission extension,
        none: volume alone changes nothing."""
        glass = extensions.get("KHR_materials_transmission")
        if not isinstance(glass, dict):
            return {}
        t = _number(glass.get("transmissionFactor"), 0.0)
        keys = {"transmission": min(max(t, 0.0), 1.0)}
        if keys["transmission"] > 0 and not self._warned_glass:
            self._warned_glass = True
            warn(f"{self.src}: KHR_materials_transmission is drawn as thin glass under illumination pbr: "
                 "no refraction and no rough transmission (behind is seen unbent and sharp)")
        volume = extensions.get("KHR_materials_volume")
        if isinstance(volume, dict):
            colour = np.clip(_numbers(volume.get("attenuationColor"), 3, (1.0, 1.0, 1.0)), 0.0, 1.0)
            distance = _number(volume.get("attenuationDistance"), 0.0)
            keys.update(attenuation_color=tuple(float(x) for x in colour),
                        attenuation_distance=distance if distance > 0 else 0.0,
                        thickness=max(_number(volume.get("thicknessFactor"), 0.0), 0.0))
        return keys

    def _glass_maps(self, mat: dict, index: int, uv_sets: dict[int, np.ndarray]) -> list:
        """[(picture, its uvs) or None] of thin glass's transmissionTexture (t = factor·R) and the volume's
        thicknessTexture (thickness = factor·G), read per texel where ``_glass_keys`` makes glass: a
        transmission factor > 0 under glTF's own BRDF; the thickness only where the volume tints (a finite
        distance, a factor > 0)."""
        extensions = mat.get("extensions") if isinstance(mat.get("extensions"), dict) else {}
        glass = extensions.get("KHR_materials_transmission")
        if _specular_glossiness(mat) is not None or not isinstance(glass, dict) \
                or _number(glass.get("transmissionFactor"), 0.0) <= 0.0:
            return [None, None]
        volume = extensions.get("KHR_materials_volume")
        volume = volume if isinstance(volume, dict) else {}
        tints = _number(volume.get("attenuationDistance"), 0.0) > 0.0 and _number(volume.get("thicknessFactor"), 0.0) > 0.0
        return [self._data_map(glass.get("transmissionTexture"), index, uv_sets),
                self._data_map(volume.get("thicknessTexture"), index, uv_sets) if tints else None]

    def _metallic_roughness_keys(self, pbr: dict) -> dict:
        # trimesh kept the factor in 8 bits; kept so, a file shades as it did when trimesh read it.
        base = np.round(np.clip(_numbers(pbr.get("baseColorFactor"), 4, (1.0, 1.0, 1.0, 1.0))[:3], 0, 1) * 255) / 255
        packed = pbr.get("metallicRoughnessTexture")
        picture = self._picture_of(packed["index"]) if isinstance(packed, dict) and "index" in packed else None
        return pbr_keys(base, _number(pbr.get("metallicFactor"), 1.0), _number(pbr.get("roughnessFactor"), 1.0), picture)

    def _layer_picture(self, info, mode: str):
        """A layer's textureInfo's picture in ``mode``, as floats in [0, 1], or None (absent or unreadable)."""
        picture = self._picture_of(info["index"]) if isinstance(info, dict) and "index" in info else None
        if picture is None:
            return None
        try:
            return np.asarray(picture.convert(mode), dtype=np.float64) / 255.0
        except (OSError, ValueError):
            return None

    def _texture(self, texture_index, material_index: int):
        """The Texture of textures[texture_index], with its sampler's wrap modes, or None."""
        if texture_index not in self._textures:
            tex = self.buffers.item("textures", texture_index, f"materials[{material_index}]")
            picture = self._picture_of(texture_index)
            hint = TextureHint(self._wrap(tex))
            self._textures[texture_index] = None if picture is None else texture_of(picture, hint, self.src)
        return self._textures[texture_index]

    def _wrap(self, tex: dict) -> tuple[str, str]:
        sampler = tex.get("sampler")
        sampler = self.buffers.item("samplers", sampler, "a texture") if sampler is not None else {}
        return (GLTF_WRAPS.get(sampler.get("wrapS", 10497), "repeat"), GLTF_WRAPS.get(sampler.get("wrapT", 10497), "repeat"))

    def _picture_of(self, texture_index):
        """The PIL image textures[texture_index] shows, or None: a missing file (warned of once, by the
        loader, beside the others) or an unreadable picture keeps the colour factor."""
        tex = self.buffers.item("textures", texture_index, "a material")
        webp = (tex.get("extensions") or {}).get("EXT_texture_webp")
        # The WebP picture first (Pillow decodes it), else the fallback a file that only uses the extension holds.
        sources = [webp.get("source")] if isinstance(webp, dict) and webp.get("source") is not None else []
        for source in sources + ([tex["source"]] if tex.get("source") is not None else []):
            if source not in self._pictures:
                self._pictures[source] = self._read_picture(source)
            if self._pictures[source] is not None:
                return self._pictures[source]
        return None

    def _read_picture(self, source):
        image = self.buffers.item("images", source, "a texture")
        try:
            if "bufferView" in image:
                data = bytes(self.buffers.view(image["bufferView"])[0])
            else:
                data = self.buffers.uri_bytes(image.get("uri"), f"images[{source}]")
        except MissingFile:
            return None  # missing: warned of with the file's other missing pictures
        try:  # one too large is refused from its header, in one line
            where = f"images[{source}] ({image['uri'] if isinstance(image.get('uri'), str) else 'its bufferView'})"
            with open_picture_file(data, f"{self.src}: {where[:200]}") as im:
                im.load()
                return im.copy()
        except (OSError, UnidentifiedImageError, ValueError):
            return None
