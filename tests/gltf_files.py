"""A small glTF 2.0 writer for tests: buffers, views and accessors from numpy arrays, written as .gltf
(the buffer as a data: URI or a file beside it) or .glb. Tests build every glTF they read with it or
with trimesh; none depends on a downloaded file."""

from __future__ import annotations

import base64
import io
import json
import struct

import numpy as np
from PIL import Image

COMPONENT = {np.dtype("int8"): 5120, np.dtype("uint8"): 5121, np.dtype("int16"): 5122, np.dtype("uint16"): 5123,
             np.dtype("uint32"): 5125, np.dtype("float32"): 5126}
TYPE = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}


class Gltf:
    """One file being built: ``doc`` is its JSON, ``blob`` its one buffer."""

    def __init__(self):
        self.doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": []}], "nodes": [], "meshes": [],
                    "accessors": [], "bufferViews": [], "buffers": [{"byteLength": 0}]}
        self.blob = bytearray()

    def _add(self, key: str, item: dict) -> int:
        self.doc.setdefault(key, []).append(item)
        return len(self.doc[key]) - 1

    def view(self, data: bytes, stride: int | None = None) -> int:
        self.blob += b"\0" * (-len(self.blob) % 4)
        v = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if stride:
            v["byteStride"] = stride
        self.blob += data
        return self._add("bufferViews", v)

    def accessor(self, values, dtype="float32", normalized=False, **extra) -> int:
        """An accessor of ``values`` (N, k) or (N,) stored as ``dtype`` in a view of its own; ``extra``
        fields (a sparse table, a view of another layout) replace the defaults."""
        a = np.asarray(values)
        a = a.reshape(len(a), -1).astype(dtype)
        acc = {"bufferView": self.view(a.tobytes()), "componentType": COMPONENT[a.dtype], "count": len(a),
               "type": TYPE[a.shape[1]]}
        if normalized:
            acc["normalized"] = True
        acc.update(extra)
        return self._add("accessors", {k: v for k, v in acc.items() if v is not None})

    def primitive(self, positions, faces=None, mode=None, **attributes) -> dict:
        prim = {"attributes": {"POSITION": self.accessor(positions)}}
        for name, values in attributes.items():
            prim["attributes"][name] = values if isinstance(values, int) else self.accessor(values)
        if faces is not None:
            prim["indices"] = self.accessor(np.asarray(faces).reshape(-1), "uint32")
        if mode is not None:
            prim["mode"] = mode
        return prim

    def mesh(self, *primitives) -> int:
        return self._add("meshes", {"primitives": list(primitives)})

    def node(self, root=True, **fields) -> int:
        i = self._add("nodes", fields)
        if root:
            self.doc["scenes"][0]["nodes"].append(i)
        return i

    def material(self, **fields) -> int:
        return self._add("materials", fields)

    def picture(self, rgb, size=(4, 4), sampler=None) -> int:
        """A texture of a PNG stored in the buffer (an image by bufferView): solid ``rgb``, or ``rgb`` itself
        where it is an (H, W, 3) or (H, W, 4) array of 8-bit texels (row 0 the picture's top; RGBA keeps its alpha)."""
        out = io.BytesIO()
        pixels = np.asarray(rgb, np.uint8)
        Image.fromarray(pixels if pixels.ndim == 3 else np.full((*size, 3), rgb, np.uint8)).save(out, format="PNG")
        image = self._add("images", {"bufferView": self.view(out.getvalue()), "mimeType": "image/png"})
        tex = {"source": image}
        if sampler is not None:
            tex["sampler"] = self._add("samplers", sampler)
        return self._add("textures", tex)

    def _finished(self) -> dict:
        doc = json.loads(json.dumps(self.doc))
        doc["buffers"][0]["byteLength"] = len(self.blob)
        return doc

    def write_gltf(self, path, doc=None):
        doc = doc or self._finished()
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(self.blob).decode()
        path.write_text(json.dumps(doc))
        return path

    def write_glb(self, path, doc=None):
        text = json.dumps(doc or self._finished()).encode()
        text += b" " * (-len(text) % 4)
        blob = bytes(self.blob) + b"\0" * (-len(self.blob) % 4)
        body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(blob), 0x004E4942) + blob
        path.write_bytes(b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body)
        return path


# A unit square in z = 0 as two triangles facing +z, with corner UVs (glTF's v down).
SQUARE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
SQUARE_FACES = np.array([[0, 1, 2], [0, 2, 3]])
SQUARE_UV = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], float)


def square_file(**attributes) -> Gltf:
    """A builder holding one node with one square primitive, ``attributes`` beside its POSITION."""
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(SQUARE, SQUARE_FACES, **attributes)))
    return g
