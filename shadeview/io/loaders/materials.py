"""What a file's materials and vertex attributes become: colours, texture coordinates, Material keys, a texture.

README's mapping table, in code: OBJ/MTL materials as trimesh reads them into
the classic model's ka, kd, ks, shininess and ke; glTF's metallic-roughness
numbers (``pbr_keys``, which ``gltf.materials`` also uses); vertex colours
as stored; the diffuse picture with the wrap modes and the MTL offset
and scale trimesh drops (the format modules read those into ``TextureHint``). No GL.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from PIL import UnidentifiedImageError

from shadeview.core.errors import MeshError, warn
from shadeview.io.loaders.records import Appearance, appearance_of
from shadeview.model.texture import Texture, has_alpha, open_picture_file

REPEAT = ("repeat", "repeat")


@dataclass(frozen=True)
class TextureHint:
    """What a file says of one material's diffuse texture, beyond the picture trimesh gives."""

    wrap: tuple[str, str] = REPEAT  # (u, v)
    offset: tuple[float, float] = (0.0, 0.0)  # MTL -o: uv' = uv * scale + offset
    scale: tuple[float, float] = (1.0, 1.0)
    picture: str | None = None  # MTL: the picture's path, for when trimesh could not open it
    normal: "TextureHint | None" = None  # MTL norm: the normal map's own hint (its picture, wrap, offset, scale)
    normal_scale: float = 1.0  # its -bm

    @property
    def moves_uvs(self) -> bool:
        return self.offset != (0.0, 0.0) or self.scale != (1.0, 1.0)


class Hints:
    """The hints of one file, looked up by a trimesh material (by its name, which both formats keep)."""

    def __init__(self, by_name: dict[str, TextureHint] | None = None, shared: TextureHint | None = None):
        self.by_name = by_name or {}
        self.shared = shared or TextureHint()

    def for_material(self, material) -> TextureHint:
        return self.by_name.get(getattr(material, "name", None), self.shared)


def appearance(geom, n_vertices: int, src: str, hints=None) -> tuple[Appearance, object, object]:
    """(appearance, vertex colours or None, uvs or None) of a trimesh geometry, by README's mapping table;
    ``hints`` say how the file's textures wrap and where an MTL moves them."""
    hints = hints if hints is not None else Hints()
    visual = geom.visual
    colors = uvs = material = texture = normal = None
    if getattr(visual, "kind", None) == "vertex":
        rgb = np.asarray(visual.vertex_colors, dtype=np.float64)[:, :3] / 255.0
    else:  # glTF's COLOR_0 beside a material: trimesh keeps it among the vertex attributes
        attributes = getattr(visual, "vertex_attributes", None)
        rgb = _unit_colors(attributes.get("color")) if attributes is not None else None
    if rgb is not None and rgb.shape == (n_vertices, 3) and np.isfinite(rgb).all():
        colors = rgb  # as stored: load_parts says how they are coded
    mat = getattr(visual, "material", None)
    uv = getattr(visual, "uv", None)
    if uv is not None and np.shape(uv) == (n_vertices, 2) and np.isfinite(uv).all():
        uvs = np.asarray(uv, dtype=np.float64)  # kept for a texture the scene may put on the mesh
    if mat is not None and hasattr(visual, "uv") and not _made_up(mat):
        material, image = material_keys(mat, src)
        hint = hints.for_material(mat)
        if image is None and hint.picture is not None:  # a map_Kd with options, whose name trimesh misread
            image = open_picture(hint.picture)
            if image is None:
                warn(f"{src}: the material's picture {hint.picture} is missing or unreadable; "
                     "its colour factor is used")
        file_uvs = uvs
        if image is not None and uvs is not None:
            if hint.moves_uvs:
                uvs = uvs * np.asarray(hint.scale) + np.asarray(hint.offset)
            texture = texture_of(image, hint, src)
        if hint.normal is not None and file_uvs is not None:
            normal, uvs = _normal_map(hint, file_uvs, uvs, texture is not None, src)
    name = getattr(mat, "name", None)
    look = appearance_of(material, src, f"material {name}" if name else "material", texture=texture,
                         normal_map=None if normal is None else normal[0], normal_scale=1.0 if normal is None else normal[1])
    return look, colors, uvs


def _normal_map(hint: TextureHint, file_uvs, uvs, textured: bool, src: str):
    """((normal map, scale) or None, uvs) of an MTL ``norm``: a mesh has one UV set, which the tangents
    follow, so a normal map moved otherwise than the diffuse picture is skipped with a warning."""
    own = hint.normal
    if textured and (own.offset, own.scale) != (hint.offset, hint.scale):
        warn(f"{src}: the normal map {own.picture} is moved otherwise than its diffuse picture; it is skipped "
             "(a mesh carries one set of texture coordinates)")
        return None, uvs
    image = open_picture(own.picture)
    texture = None if image is None else texture_of(image, own, src)
    if texture is None:
        warn(f"{src}: the normal map {own.picture} is missing or unreadable; the surface is left smooth")
        return None, uvs
    if not textured and own.moves_uvs:
        uvs = file_uvs * np.asarray(own.scale) + np.asarray(own.offset)
    return (texture, hint.normal_scale), uvs  # MTL has no emission picture


def texture_of(image, hint: TextureHint, src: str):
    """A Texture of a PIL image, wrapped as ``hint`` says, or None where the picture is unreadable
    (the surface then keeps its colour factor). A picture with opacity keeps it as the texture's alpha."""
    try:
        pixels = np.asarray(image.convert("RGBA" if has_alpha(image) else "RGB"))
        return Texture(pixels, *hint.wrap, source=f"{src} (texture)")
    except (OSError, ValueError, MeshError):
        return None


def _unit_colors(values) -> np.ndarray | None:
    """RGB in [0, 1] from a colour attribute stored as floats or as normalised 8- or 16-bit integers."""
    if values is None:
        return None
    c = np.asarray(values)
    if c.ndim != 2 or c.shape[1] < 3:
        return None
    scale = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(c.dtype, 1.0)
    return np.clip(c[:, :3].astype(np.float64) / scale, 0.0, 1.0)


def _made_up(mat) -> bool:
    """trimesh's stand-in for texture coordinates without a material: a grey SimpleMaterial with a
    2x2 grey picture and none of a file's keys. It is not the file's, so it must not darken the mesh."""
    image = getattr(mat, "image", None)
    return (type(mat).__name__ == "SimpleMaterial" and vars(mat).get("_name") is None and not getattr(mat, "kwargs", None)
            and "_glossiness" not in vars(mat) and image is not None and image.size == (2, 2)
            and len(np.unique(np.asarray(image).reshape(4, -1), axis=0)) == 1)


def open_picture(path: str):
    """A PIL image of ``path``, or None where it is missing or unreadable (the colour factor then stays);
    one too large or no regular file is a one-line MeshError (``open_picture_file``)."""
    try:
        with open_picture_file(path) as im:
            im.load()
            return im.copy()
    except (OSError, UnidentifiedImageError, ValueError):
        return None


def material_keys(mat, src: str = "<file>") -> tuple[dict, object]:
    """The Material keys a file's material sets, and its diffuse picture (a PIL image or None):
    a glTF PBRMaterial's by ``_pbr_keys``, an OBJ/MTL SimpleMaterial's by ``_mtl_keys``."""
    if hasattr(mat, "baseColorFactor") or hasattr(mat, "metallicFactor"):
        return _pbr_keys(mat), getattr(mat, "baseColorTexture", None)
    return _mtl_keys(mat, src), getattr(mat, "image", None)


def _pbr_keys(mat) -> dict:
    """glTF's metallic-roughness in the classic model's keys (``pbr_keys``; README's mapping table)."""
    base = np.asarray(_rgb(mat.baseColorFactor) if mat.baseColorFactor is not None else (1.0, 1.0, 1.0))
    metal = 1.0 if getattr(mat, "metallicFactor", None) is None else float(mat.metallicFactor)
    rough = 1.0 if getattr(mat, "roughnessFactor", None) is None else float(mat.roughnessFactor)
    return pbr_keys(base, metal, rough, getattr(mat, "metallicRoughnessTexture", None))


def pbr_keys(base, metal: float, rough: float, packed=None) -> dict:
    """glTF's metallic-roughness in the classic model's keys (README's derivation beside the mapping table).

    The base colour factor b and metalness m give ka = b (under a uniform ambient light a
    metal shows its base colour, a dielectric its diffuse colour), kd = b·(1 − m) (a metal
    scatters no light diffusely) and ks = 0.04·(1 − m) + b·m (metallic-roughness's reflectance
    at normal incidence: white 0.04 for a dielectric, b for a metal). The roughness r gives
    the shininess of the Phong lobe matching Blinn's 2/α² − 2 with α = r², a quarter of it,
    in [1, 10⁴]. A metallicRoughnessTexture (``packed``, a PIL image or None) scales m and r
    by its mean blue and green: the material's own keys, one a material; where a glTF object
    carries the picture (MaterialMaps) the shaders apply this mapping at each texel instead.
    """
    base = np.asarray(base, dtype=np.float64)
    if packed is not None:
        try:
            texels = np.asarray(packed.convert("RGB"), dtype=np.float64) / 255.0  # linear, as glTF stores it
            rough, metal = rough * float(texels[..., 1].mean()), metal * float(texels[..., 2].mean())
        except (OSError, ValueError):
            pass  # an unreadable picture: the factors alone
    metal = min(max(metal, 0.0), 1.0)
    return {"kd": tuple(base * (1 - metal)), "ka": tuple(base),
            "ks": tuple(0.04 * (1 - metal) + base * metal), "shininess": shininess_of(rough)}


def shininess_of(rough: float) -> float:
    """The Phong exponent of a roughness r in [0, 1]: Blinn's 2/α² − 2 with α = r², a quarter of it, in [1, 10⁴]."""
    alpha2 = max(min(max(rough, 0.0), 1.0) ** 4, 1e-8)
    return float(min(max((2.0 / alpha2 - 2.0) / 4.0, 1.0), 1e4))


def _mtl_keys(mat, src: str = "<file>") -> dict:
    """OBJ/MTL's keys as they are: Ka, Kd, Ks, Ns give ka, kd, ks, shininess (those the file sets);
    Ke the emission, d (or 1 − Tr) below 1 a blended material of that alpha."""
    keys = {}
    for key, attr in (("ka", "ambient"), ("kd", "diffuse"), ("ks", "specular")):
        value = getattr(mat, attr, None)
        if value is not None:
            keys[key] = _rgb(value)
    gloss = getattr(mat, "glossiness", None)
    if gloss is not None and np.isfinite(gloss):
        # Ns below 1 (0 is common) would make (R·V)^n light every point alike: 1 is the broadest lobe.
        keys["shininess"] = float(min(max(gloss, 1.0), 1e4))
    emission = _emission((getattr(mat, "kwargs", None) or {}).get("ke"))  # trimesh keeps Ke as words
    if emission is not None:
        keys["ke"] = emission
    if {"ka", "kd", "ks", "ke"} & keys.keys():
        keys["color_space"] = "srgb"  # as three.js reads MTL colours: a colour-managed scene decodes them
    keys.update(_dissolve(mat, src))
    return keys


def _dissolve(mat, src: str) -> dict:
    """MTL ``d`` (opacity) or ``Tr`` (transparency, 1 − d; ``d`` wins where both are given): below 1, a
    blended material of that alpha, except ``Tr 1`` alone (``_tr_one``); a value that is not a number in
    [0, 1] is an error naming it."""
    words = getattr(mat, "kwargs", None) or {}
    for key, opacity in (("d", lambda x: x), ("tr", lambda x: 1.0 - x)):
        if key not in words:
            continue
        try:
            value = float((words[key] or [None])[0])
        except (TypeError, ValueError):
            value = math.nan
        if not 0.0 <= value <= 1.0:  # NaN too
            name = getattr(mat, "name", "?")
            raise MeshError(f"{src}: material {name}: {'d' if key == 'd' else 'Tr'} must be a number in [0, 1], "
                            f"got {' '.join(map(str, words[key]))!r}")
        alpha = opacity(value)
        if key == "tr" and alpha <= 0.0:
            return _tr_one(src)
        return {"alpha_mode": "blend", "alpha": alpha} if alpha < 1.0 else {}
    return {}


def _tr_one(src: str) -> dict:
    """``Tr 1`` with no ``d``: read as the MTL convention says, the material would vanish. MeshLab and
    openMVS wrote it for opaque materials (Tr as opacity), so it is drawn opaque, as three.js's MTLLoader
    does with its invertTrProperty option. The words name no material, so the file warns once (core.errors)."""
    warn(f"{src}: a material gives Tr 1 and no d, which would make it invisible; it is drawn opaque, reading Tr "
         "as opacity as MeshLab and openMVS wrote it (three.js's invertTrProperty convention)")
    return {}


def _emission(words) -> tuple[float, ...] | None:
    """MTL ``Ke r g b`` (or one grey value) as floats >= 0, or None where it is absent or not numbers."""
    try:
        values = [float(w) for w in (words or [])]
    except (TypeError, ValueError):
        return None
    values = values[:1] * 3 if len(values) == 1 else values[:3]
    if len(values) != 3 or not all(np.isfinite(values)):
        return None
    return tuple(max(v, 0.0) for v in values)


def _rgb(values, scale=255.0) -> tuple[float, ...]:
    """The first three of ``values`` divided by ``scale`` and clipped to [0, 1], as floats."""
    return tuple(float(x) for x in np.clip(np.asarray(values, dtype=np.float64)[:3] / scale, 0.0, 1.0))
