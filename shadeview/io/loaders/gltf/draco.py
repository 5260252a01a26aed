"""glTF's KHR_draco_mesh_compression, decoded with DracoPy (the optional extra ``shadeview[draco]``). No GL.

A compressed primitive keeps its accessors (their count, type and component type) but not their data:
its extension names a bufferView holding the Draco mesh and, for each attribute, the Draco unique id of the
attribute that holds it. ``decode_primitive`` decodes that mesh once and hands the buffers each accessor's
values (``Buffers.decoded``), so the reader reads positions, normals, texture coordinates, colours (and
joints and weights) and the indices through the same accessor path as any other file's; quantized values
come back dequantized by Draco itself.
"""

from __future__ import annotations

import numpy as np

from shadeview.core.errors import MeshError
from shadeview.io.loaders.gltf.buffers import COMPONENTS, Buffers

NAME = "KHR_draco_mesh_compression"
INSTALL = "pip install shadeview[draco]"


def draco_of(prim: dict) -> dict | None:
    """The primitive's KHR_draco_mesh_compression object, or None."""
    ext = (prim.get("extensions") or {}).get(NAME) if isinstance(prim.get("extensions"), dict) else None
    return ext if isinstance(ext, dict) else None


def _has_fallback(buffers: Buffers, prim: dict) -> bool:
    """Whether every accessor the primitive names has data of its own (the uncompressed fallback)."""
    names = list((prim.get("attributes") or {}).values()) + ([prim["indices"]] if "indices" in prim else [])
    return all("bufferView" in buffers.item("accessors", a, "a Draco primitive") for a in names)


def decode_primitive(buffers: Buffers, prim: dict, where: str) -> None:
    """Decode a Draco-compressed primitive into ``buffers.decoded`` (accessor index -> values). Without
    DracoPy, a primitive that carries the uncompressed fallback is read from it; one that does not is refused
    in one line naming the extra to install."""
    ext = draco_of(prim)
    if ext is None:
        return
    try:
        import DracoPy
    except ImportError:
        if _has_fallback(buffers, prim):
            return
        raise MeshError(f"{buffers.src}: {where} is Draco-compressed ({NAME}); decoding it needs DracoPy: "
                        f"{INSTALL}") from None
    data, _ = buffers.view(ext.get("bufferView"))
    try:
        mesh = DracoPy.decode(bytes(data))
    except Exception as exc:  # DracoPy raises its own types (and plain ones) for a broken stream
        raise MeshError(f"{buffers.src}: {where}'s Draco data does not decode ({type(exc).__name__})") from None
    ids = ext.get("attributes")
    if not isinstance(ids, dict):
        raise MeshError(f"{buffers.src}: {where}.extensions.{NAME}.attributes must map names to Draco ids")
    attrs = prim.get("attributes") or {}
    for name, uid in ids.items():
        if name not in attrs:
            continue  # glTF: the extension may hold attributes the primitive does not use
        attr = mesh.get_attribute_by_unique_id(uid) if isinstance(uid, int) and not isinstance(uid, bool) else None
        if attr is None:
            raise MeshError(f"{buffers.src}: {where}'s Draco mesh has no attribute of unique id {uid!r} for {name}")
        values = np.asarray(attr["data"])
        buffers.decoded[attrs[name]] = _as_accessor(buffers, attrs[name], values.reshape(len(values), -1), where, name)
    if "indices" in prim:
        faces = np.asarray(mesh.faces).reshape(-1, 1)
        buffers.decoded[prim["indices"]] = _as_accessor(buffers, prim["indices"], faces, where, "indices")


def _as_accessor(buffers: Buffers, index, values: np.ndarray, where: str, name: str) -> np.ndarray:
    """Decoded values in the accessor's component type, so its normalized flag reads them as for any file."""
    acc = buffers.item("accessors", index, f"{where}.{name}")
    dtype = COMPONENTS.get(acc.get("componentType"))
    if dtype is None:
        raise MeshError(f"{buffers.src}: {where}.{name}'s accessor has componentType {acc.get('componentType')!r}")
    if dtype.kind == "f" or values.dtype == dtype:
        return values.astype(dtype, copy=False)
    info = np.iinfo(dtype)
    if values.dtype.kind == "f" or (values.size and (values.min() < info.min or values.max() > info.max)):
        raise MeshError(f"{buffers.src}: {where}.{name}: the Draco values do not fit the accessor's {dtype.name}")
    return values.astype(dtype)
