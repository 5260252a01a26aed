"""What the mesh readers hand ``load_parts``: a geometry as its file gives it (``RawPart``) and what the file
says it looks like (``Appearance``). No GL, no trimesh.

Every reader returns RawParts: the fast ones of PLY, STL, OBJ and OFF (``read_fast``), glTF's
(``gltf.read_parts``) and trimesh's (``trimesh_scene.read_parts``); ``load_parts`` makes a Mesh and a
``Part`` of each. A file's material becomes a ``Material`` once, where its reader maps the file's keys
(``appearance_of``), and is checked there: ``Scene`` passes a checked Material through unchecked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shadeview.core.errors import MeshError
from shadeview.model import schema as S
from shadeview.model.materials import Material, material_from_keys
from shadeview.model.texture import Texture


@dataclass(frozen=True, eq=False)
class Appearance:
    """A geometry's material and pictures, as its file gives them (README's mapping table)."""

    material: Material | None = None
    """The file's material over Material's defaults, checked; None: the file gives none (the scene's applies)."""
    file_keys: frozenset[str] = frozenset()
    """The Material fields the file sets; a scene's [material] sets the others (``scene_file.objects_from_parts``)."""
    texture: Texture | None = None
    """The diffuse (base colour) picture, or None."""
    normal_map: Texture | None = None
    """A tangent-space normal map (glTF normalTexture, MTL norm), read as data, or None."""
    normal_scale: float = 1.0
    """The normal map's scale (glTF normalTexture.scale, MTL -bm)."""
    emission_map: Texture | None = None
    """An sRGB picture the emission factor multiplies (glTF emissiveTexture), or None."""
    material_maps: object = None
    """glTF's metallic-roughness and occlusion pictures (a texture.MaterialMaps), or None."""


PLAIN = Appearance()  # no material, no picture: the scene's material applies


def appearance_of(keys: dict | None, src: str, where: str = "material", **pictures) -> Appearance:
    """The Appearance of the Material keys a file's material sets (None or none: no material) and its pictures;
    the Material is made and checked here, once. A value out of its range is a one-line MeshError naming
    it from ``where`` (the file's name for the material)."""
    if not keys:  # a material that sets nothing leaves the object the scene's, as no material does
        return Appearance(**pictures)
    try:
        material = material_from_keys(keys, where)
    except S.Invalid as exc:
        raise MeshError(f"{src}: {exc}") from None
    # The file's illumination model is a default: a scene's [material] may name another (the classic
    # mapping of a glTF file, illumination = "phong"), though the file sets it.
    return Appearance(material, frozenset(keys) - {"illumination"}, **pictures)


@dataclass(frozen=True, eq=False)
class RawPart:
    """One geometry of a file as its reader gives it, before ``Mesh.from_arrays`` checks it."""

    positions: np.ndarray
    """(V, 3) vertex positions, float64: in the world, or in the mesh's own frame where ``instances`` is set."""
    faces: np.ndarray
    """(F, 3) vertex indices, int64, counter-clockwise seen from outside."""
    normals: np.ndarray | None = None
    """(V, 3) the vertex normals the file stores, or None."""
    colors: np.ndarray | None = None
    """(V, 3) vertex colours in [0, 1] as stored (``load_parts`` says how the format codes them), or None."""
    uvs: np.ndarray | None = None
    """(V, 2) texture coordinates, v = 0 at the picture's bottom: the set the normal map (and its tangents)
    reads, else the base colour's, else the file's first; or None."""
    uvs2: np.ndarray | None = None
    """(V, 2) a second set, read by the pictures whose ``uv_set`` is 1 (glTF), or None."""
    tangents: np.ndarray | None = None
    """(V, 4) the file's unit tangents and handedness w = ±1 (glTF TANGENT), or None."""
    name: str = ""
    """The node's name (glTF: its name, else ``node<i>``; trimesh: its node)."""
    appearance: Appearance = PLAIN
    """The geometry's material and pictures."""
    instances: np.ndarray | None = None
    """(N, 4, 4) world matrices (glTF EXT_mesh_gpu_instancing), or None: the geometry is in the world."""
