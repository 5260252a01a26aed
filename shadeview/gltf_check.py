"""What a glTF file asks of its reader, checked before trimesh reads it, so a
file the loader cannot show right is refused in shadeview's own words instead
of showing an empty or wrong picture. Reads the JSON only (the .gltf text, or
a .glb's first chunk); no GL, no trimesh."""

from __future__ import annotations

import json
import os
import struct
from urllib.parse import unquote

from .errors import MeshError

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
