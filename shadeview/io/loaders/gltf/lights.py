"""A glTF file's own lights (KHR_lights_punctual), placed by their nodes, as the scene's light types. No GL.

The extension's lights are the chapter's: directional, point and spot with an inner and outer cone. Each
light sits on a node and looks down its node's −Z; a node's scale moves and turns it but changes no property
of the light (the extension's rule). The units are physical and map onto the classic model so:

- directional: ``intensity`` lux × ``color`` is Ip;
- point and spot: ``intensity`` candela × ``color`` is Ip, with glTF's inverse-square falloff, attenuation
  (c, l, q) = (0, 0, 1), and its ``range`` as the light's range window;
- spot: ``outerConeAngle`` (default π/4) is the cutoff, ``innerConeAngle`` (default 0) the inner angle, and
  the falloff between them glTF's own (``falloff = "gltf"``).
"""

from __future__ import annotations

import math
import os
import struct

import numpy as np

from shadeview.core.errors import MeshError
from shadeview.io.loaders.gltf.buffers import read_container
from shadeview.io.loaders.gltf.document import check_document, parse_json
from shadeview.io.loaders.gltf.scene import MALFORMED, scene_nodes
from shadeview.model.lights import DirectionalLight, PointLight, SpotLight

EXTENSION = "KHR_lights_punctual"


def read_lights(src: str) -> list:
    """The lights of ``src``'s scene (its nodes' KHR_lights_punctual lights, in node order), in world
    coordinates; [] for a file without any."""
    doc = parse_json(_json_text(src), src)
    try:
        check_document(doc, src)
        return file_lights(doc, src)
    except MeshError:
        raise
    except MALFORMED as exc:
        raise MeshError(f"{src}: a malformed glTF light (a field of the wrong type or value: "
                        f"{type(exc).__name__})") from None


def _json_text(src: str) -> bytes:
    """The file's JSON: a well-formed .glb's first chunk read alone, since the lights need none of its binary
    chunk (a scene's mesh file is read twice, once for its parts); anything else as ``read_container`` reads it,
    with its errors."""
    try:
        with open(src, "rb") as fh:
            head = fh.read(20)
            if len(head) == 20 and head[:4] == b"glTF":
                version, _, length, kind = struct.unpack_from("<IIII", head, 4)
                if version == 2 and kind == 0x4E4F534A and length <= os.path.getsize(src) - 20:
                    return fh.read(length)
    except OSError:
        pass
    return read_container(src)[0]


def file_lights(doc: dict, src: str) -> list:
    """The lights every node of the document's scene carries, placed by the node's world matrix."""
    table = (doc.get("extensions") or {}).get(EXTENSION)
    defined = table.get("lights") if isinstance(table, dict) else None
    nodes = doc.get("nodes") or []
    if not any(isinstance(n, dict) and EXTENSION in (n.get("extensions") or {}) for n in nodes):
        return []
    if not isinstance(defined, list):
        raise MeshError(f"{src}: a node names a {EXTENSION} light, and the file defines none "
                        f"(extensions.{EXTENSION}.lights)")
    out = []
    for index, world in scene_nodes(doc, src):
        ext = (doc["nodes"][index].get("extensions") or {}).get(EXTENSION)
        if ext is None:
            continue
        which = ext.get("light") if isinstance(ext, dict) else None
        if isinstance(which, bool) or not isinstance(which, int) or not 0 <= which < len(defined):
            raise MeshError(f"{src}: nodes[{index}] names light {which!r}; the file defines {len(defined)} "
                            f"({EXTENSION})")
        out.append(placed_light(defined[which], np.asarray(world, dtype=np.float64), src, f"lights[{which}]"))
    return out


def placed_light(light: dict, world: np.ndarray, src: str, where: str):
    """One KHR_lights_punctual light at the node whose world matrix is ``world``."""
    where = f"extensions.{EXTENSION}.{where}"
    if not isinstance(light, dict):
        raise MeshError(f"{src}: {where} must be an object")
    kind = light.get("type")
    color = _numbers(light.get("color", [1.0, 1.0, 1.0]), 3, f"{where}.color", src)
    intensity = float(light.get("intensity", 1.0))
    if not (math.isfinite(intensity) and intensity >= 0.0) or (color < 0.0).any():
        raise MeshError(f"{src}: {where}: intensity and color must be finite and >= 0")
    ip = tuple(float(v) for v in color * intensity)
    position = tuple(float(v) for v in world[:3, 3])
    forward = world[:3, :3] @ np.array([0.0, 0.0, -1.0])  # the node's −Z: the way the light shines
    length = float(np.linalg.norm(forward))
    if kind in ("directional", "spot") and not (math.isfinite(length) and length > 0.0):
        raise MeshError(f"{src}: the node of {where} has a singular transform, which gives the light no direction")
    direction = tuple(float(v) for v in forward / length) if length > 0.0 else (0.0, 0.0, -1.0)
    if kind == "directional":
        return DirectionalLight(direction=direction, intensity=ip)
    if kind not in ("point", "spot"):
        raise MeshError(f"{src}: {where}.type is {kind!r}; KHR_lights_punctual defines directional, point and spot")
    range_ = light.get("range")
    if range_ is not None:
        range_ = float(range_)
        if not (math.isfinite(range_) and range_ > 0.0):
            raise MeshError(f"{src}: {where}.range must be > 0, got {light.get('range')!r}")
    inverse_square = (0.0, 0.0, 1.0)
    if kind == "point":
        return PointLight(position=position, intensity=ip, attenuation=inverse_square, range=range_)
    spot = light.get("spot")
    if not isinstance(spot, dict):
        raise MeshError(f"{src}: {where} is a spot light without its spot object")
    inner, outer = float(spot.get("innerConeAngle", 0.0)), float(spot.get("outerConeAngle", math.pi / 4))
    if not (0.0 <= inner < outer <= math.pi / 2):
        raise MeshError(f"{src}: {where}.spot: innerConeAngle {inner:g} and outerConeAngle {outer:g} must satisfy "
                        "0 <= inner < outer <= π/2")
    return SpotLight(position=position, direction=direction, intensity=ip, cutoff=math.degrees(outer),
                     inner=math.degrees(inner), attenuation=inverse_square, range=range_, falloff="gltf")


def _numbers(value, n: int, where: str, src: str) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64)
    if v.shape != (n,) or not np.isfinite(v).all():
        raise MeshError(f"{src}: {where} must hold {n} finite numbers")
    return v
