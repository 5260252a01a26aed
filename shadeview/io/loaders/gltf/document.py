"""glTF: a file's JSON (from the .gltf text, or a .glb's first chunk), what it asks of its reader checked,
the pictures it names that are missing, and its samplers' wrap modes. No GL, no trimesh.

``check_document`` refuses what the loader cannot show right, in shadeview's
own words instead of an empty or wrong picture, from the JSON alone; the file's
extensions are held against the table of ``extensions``. The file is then read
by ``scene``; trimesh's reading of it is kept only as
``trimesh_scene.read_with_trimesh``, the benchmark's comparison, which
``gltf_hints`` feeds the wrap modes trimesh drops.
"""

from __future__ import annotations

import json
import os
from urllib.parse import unquote


from shadeview.core.errors import MeshError
from shadeview.core.files import check_regular, inside
from shadeview.io.loaders.gltf.buffers import read_container
from shadeview.io.loaders.gltf.extensions import check_extensions
from shadeview.io.loaders.materials import Hints, TextureHint

GLTF_WRAPS = {10497: "repeat", 33071: "clamp", 33648: "mirror"}  # GL_REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT


def gltf_document(path: str) -> dict:
    """The JSON of a .gltf or .glb file, or a MeshError saying why there is none."""
    return parse_json(read_container(path)[0], path)


def parse_json(text: bytes, path: str) -> dict:
    """A glTF's JSON object, or a one-line MeshError."""
    try:
        doc = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        raise MeshError(f"{path}: not a glTF file (its JSON does not parse)") from None
    if not isinstance(doc, dict):
        raise MeshError(f"{path}: not a glTF file (its JSON is not an object)")
    return doc


def check_gltf(path: str) -> dict:
    """Refuse, in one line, what the loader cannot show right; otherwise return the file's JSON."""
    return check_document(gltf_document(path), path)


def check_document(doc: dict, path: str) -> dict:
    """``check_gltf`` on the JSON already read: the version, the extensions, the meshes and the buffers."""
    version = str((doc.get("asset") or {}).get("version", "")) if isinstance(doc.get("asset"), dict) else ""
    if not version.startswith("2"):
        raise MeshError(f"{path}: glTF {version or '1.0'} is not supported (glTF 2.0 only)")
    check_extensions(doc, path)
    meshes = doc.get("meshes") or []
    if not isinstance(meshes, list) or not meshes:
        raise MeshError(f"{path}: the glTF file holds no meshes")
    for m, mesh in enumerate(meshes):
        for p, prim in enumerate((mesh or {}).get("primitives") or [] if isinstance(mesh, dict) else []):
            if isinstance(prim, dict) and "POSITION" not in (prim.get("attributes") or {}):
                raise MeshError(f"{path}: meshes[{m}].primitives[{p}] has no POSITION attribute")
    nodes = doc.get("nodes") or []
    used = {n.get("mesh") for n in nodes if isinstance(n, dict) and "mesh" in n}
    if not used:
        raise MeshError(f"{path}: no node uses the file's meshes, so it shows nothing")
    for b, buf in enumerate(doc.get("buffers") or []):
        uri = buf.get("uri") if isinstance(buf, dict) else None
        if uri is None and _meshopt_fallback(buf):
            continue  # EXT_meshopt_compression's stand-in for the decoded views: no bytes, read by none
        if uri is None:
            if not path.lower().endswith(".glb") or b > 0:
                raise MeshError(f"{path}: buffers[{b}] has no uri and no binary chunk to stand for it")
            continue
        if isinstance(uri, str) and not uri.startswith("data:"):
            target = inside(path, unquote(uri))  # a URI: a space is %20, and so on; held to the file's folder
            check_regular(target)
            if not os.path.isfile(target):
                raise MeshError(f"{path}: buffers[{b}] names {uri}, which is not beside the file")
    return doc


def _meshopt_fallback(buf) -> bool:
    ext = (buf.get("extensions") or {}).get("EXT_meshopt_compression") if isinstance(buf, dict) else None
    return isinstance(ext, dict) and ext.get("fallback") is True


def missing_pictures(doc: dict, path: str) -> list[str]:
    """The image files a glTF names (percent-decoded, beside it) that are not there."""
    missing = []
    for image in doc.get("images") or []:
        uri = image.get("uri") if isinstance(image, dict) else None
        if isinstance(uri, str) and not uri.startswith("data:"):
            target = inside(path, unquote(uri))  # held to the file's folder, as its buffers are
            check_regular(target)
            if not os.path.isfile(target):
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
