"""glTF, beside trimesh's reading of it: what the file asks of its reader, what trimesh drops of its
textures, and how its nodes place their meshes. No GL, no trimesh.

``check_gltf`` refuses, before trimesh reads the file, what the loader cannot
show right, in shadeview's own words instead of an empty or wrong picture; it
reads the JSON only (the .gltf text, or a .glb's first chunk). trimesh reads
the pictures but drops how they are sampled, so ``gltf_hints`` reads the
samplers' wrap modes (repeat, clamp to edge, mirrored repeat) from that JSON.
``node_to_world`` puts a node's geometry where its transform says, normals and
winding included.
"""

from __future__ import annotations

import json
import os
import struct
from urllib.parse import unquote

import numpy as np

from ..errors import MeshError
from .materials import Hints, TextureHint

# Extensions whose data only a decoder can read: without one the geometry is garbage.
UNREADABLE = {
    "KHR_draco_mesh_compression": "Draco-compressed geometry",
    "EXT_meshopt_compression": "meshopt-compressed buffers",
    "KHR_meshopt_compression": "meshopt-compressed buffers",
    "KHR_mesh_quantization": "quantized vertex attributes",
    "KHR_texture_basisu": "Basis Universal textures",
    "EXT_texture_webp": "WebP textures",
}
TRIANGLES = 4
MODES = {0: "points", 1: "lines", 2: "line loops", 3: "line strips", 5: "triangle strips", 6: "triangle fans"}
GLTF_WRAPS = {10497: "repeat", 33071: "clamp", 33648: "mirror"}  # GL_REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT


def gltf_document(path: str) -> dict:
    """The JSON of a .gltf or .glb file, or a MeshError saying why there is none."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise MeshError(f"{path}: cannot read ({exc.strerror})") from None
    if path.lower().endswith(".glb") or data[:4] == b"glTF":
        if len(data) < 20 or data[:4] != b"glTF":
            raise MeshError(f"{path}: not a binary glTF file (no glTF header)")
        version, = struct.unpack_from("<I", data, 4)
        if version != 2:
            raise MeshError(f"{path}: binary glTF version {version} is not supported (glTF 2.0 only)")
        length, kind = struct.unpack_from("<II", data, 12)
        if kind != 0x4E4F534A or 20 + length > len(data):
            raise MeshError(f"{path}: a truncated or malformed binary glTF (its JSON chunk is missing)")
        text = data[20:20 + length]
    else:
        text = data
    try:
        doc = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        raise MeshError(f"{path}: not a glTF file (its JSON does not parse)") from None
    if not isinstance(doc, dict):
        raise MeshError(f"{path}: not a glTF file (its JSON is not an object)")
    return doc


def check_gltf(path: str) -> dict:
    """Refuse, in one line, what the loader cannot show right; otherwise return the file's JSON."""
    doc = gltf_document(path)
    version = str((doc.get("asset") or {}).get("version", "")) if isinstance(doc.get("asset"), dict) else ""
    if not version.startswith("2"):
        raise MeshError(f"{path}: glTF {version or '1.0'} is not supported (glTF 2.0 only)")
    required = doc.get("extensionsRequired") or []
    if isinstance(required, list):
        for ext in required:
            if ext in UNREADABLE:
                raise MeshError(f"{path}: needs {ext} ({UNREADABLE[ext]}), which the loader cannot decode")
    meshes = doc.get("meshes") or []
    if not isinstance(meshes, list) or not meshes:
        raise MeshError(f"{path}: the glTF file holds no meshes")
    for m, mesh in enumerate(meshes):
        for p, prim in enumerate((mesh or {}).get("primitives") or [] if isinstance(mesh, dict) else []):
            mode = prim.get("mode", TRIANGLES) if isinstance(prim, dict) else TRIANGLES
            if mode != TRIANGLES:
                what = MODES.get(mode, f"mode {mode}")
                raise MeshError(f"{path}: meshes[{m}].primitives[{p}] draws {what}; only triangle lists are supported")
            if isinstance(prim, dict) and "POSITION" not in (prim.get("attributes") or {}):
                raise MeshError(f"{path}: meshes[{m}].primitives[{p}] has no POSITION attribute")
    nodes = doc.get("nodes") or []
    used = {n.get("mesh") for n in nodes if isinstance(n, dict) and "mesh" in n}
    if not used:
        raise MeshError(f"{path}: no node uses the file's meshes, so it shows nothing")
    folder = os.path.dirname(os.path.abspath(path))
    for b, buf in enumerate(doc.get("buffers") or []):
        uri = buf.get("uri") if isinstance(buf, dict) else None
        if uri is None:
            if not path.lower().endswith(".glb") or b > 0:
                raise MeshError(f"{path}: buffers[{b}] has no uri and no binary chunk to stand for it")
            continue
        if isinstance(uri, str) and not uri.startswith("data:"):
            target = os.path.join(folder, unquote(uri))  # a URI: a space is %20, and so on
            if not os.path.isfile(target):
                raise MeshError(f"{path}: buffers[{b}] names {uri}, which is not beside the file")
    return doc


def missing_pictures(doc: dict, path: str) -> list[str]:
    """The image files a glTF names (percent-decoded, beside it) that are not there."""
    folder = os.path.dirname(os.path.abspath(path))
    missing = []
    for image in doc.get("images") or []:
        uri = image.get("uri") if isinstance(image, dict) else None
        if isinstance(uri, str) and not uri.startswith("data:") and not os.path.isfile(os.path.join(folder, unquote(uri))):
            missing.append(unquote(uri))
    return missing


def gltf_hints(doc: dict) -> Hints:
    """Each material's base-colour wrap modes, by material name (names given once only); a file whose
    textures all wrap alike gives that to every material, named or not."""
    textures, samplers = doc.get("textures") or [], doc.get("samplers") or []

    def wrap_of(info) -> tuple[str, str] | None:
        if not isinstance(info, dict) or not isinstance(info.get("index"), int):
            return None
        if not 0 <= info["index"] < len(textures) or not isinstance(textures[info["index"]], dict):
            return None
        s = textures[info["index"]].get("sampler")
        sampler = samplers[s] if isinstance(s, int) and 0 <= s < len(samplers) else {}
        sampler = sampler if isinstance(sampler, dict) else {}
        return (GLTF_WRAPS.get(sampler.get("wrapS", 10497), "repeat"), GLTF_WRAPS.get(sampler.get("wrapT", 10497), "repeat"))

    wraps, names = [], []
    for material in doc.get("materials") or []:
        if not isinstance(material, dict):
            continue
        pbr = material.get("pbrMetallicRoughness")
        wrap = wrap_of(pbr.get("baseColorTexture")) if isinstance(pbr, dict) else None
        if wrap is not None:
            wraps.append(wrap)
            names.append(material.get("name"))
    counts = {n: names.count(n) for n in names}
    by_name = {n: TextureHint(w) for n, w in zip(names, wraps) if isinstance(n, str) and counts[n] == 1}
    shared = TextureHint(wraps[0]) if wraps and all(w == wraps[0] for w in wraps) else None
    return Hints(by_name, shared)


def node_to_world(vertices: np.ndarray, faces: np.ndarray, normals, transform: np.ndarray):
    """(positions, faces, normals) of a node's geometry under its 4×4 ``transform``: the normals (or None)
    by the inverse transpose, so they stay perpendicular under non-uniform scale, and the winding turned
    where the node mirrors, so the facets keep facing out."""
    t = np.asarray(transform, dtype=np.float64)
    # A mirroring node turns the facets inside out unless the winding turns too.
    if np.linalg.det(t[:3, :3]) < 0:
        faces = faces[:, [0, 2, 1]]
    normals = _transform_normals(normals, t[:3, :3]) if normals is not None else None
    return vertices @ t[:3, :3].T + t[:3, 3], faces, normals


def _transform_normals(normals: np.ndarray, linear: np.ndarray) -> np.ndarray:
    """Normals follow the inverse transpose so they stay perpendicular under non-uniform scale."""
    try:
        inv_t = np.linalg.inv(linear).T
    except np.linalg.LinAlgError:
        raise MeshError("a scene node has a singular transform") from None
    return normals @ inv_t.T
