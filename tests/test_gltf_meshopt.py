"""EXT_meshopt_compression on files the tests compress themselves with the meshoptimizer package: vertex
streams (plain, and normals through the exponential filter encoded by hand), triangle index streams and index
sequences, each decoded to the uncompressed mesh; without the package, a one-line refusal naming the extra."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from gltf_files import COMPONENT, TYPE, Gltf
from shadeview import make_primitive
from shadeview.core.errors import MeshError
from shadeview.io.loaders import load_parts
from shadeview.io.loaders.gltf import read_parts

mo = pytest.importorskip("meshoptimizer")

EXP = -15  # the exponential filter's shared exponent for the normals: each component m · 2^-15, m in 24 bits


def _exp_encoded(values: np.ndarray) -> np.ndarray:
    """EXPONENTIAL's input by hand (the extension's spec): each 32-bit word a signed 24-bit mantissa under a
    signed 8-bit exponent, the value m · 2^e."""
    m = np.round(values * 2.0**-EXP).astype(np.int64)
    return (((EXP & 0xFF) << 24) | (m & 0xFFFFFF)).astype(np.uint32)


def _sphere():
    s = make_primitive("icosphere", subdivisions=2, normals="exact")
    return s.positions.astype(np.float32), s.faces.astype(np.uint32), s.vertex_normals.astype(np.float32)


def meshopt_file(path, positions, faces, normals, index_mode="TRIANGLES", index_type="uint32", required=True):
    """A glb whose every bufferView is meshopt-compressed into buffer 0, its views over buffer 1, a fallback
    of no bytes."""
    g = Gltf()
    n = len(positions)
    g.doc["buffers"].append({"byteLength": 0, "extensions": {"EXT_meshopt_compression": {"fallback": True}}})
    fallback_at = [0]

    def view(encoded: bytes, count: int, stride: int, mode: str, filt: str = "NONE", target=None) -> int:
        ext = {"buffer": 0, "byteOffset": len(g.blob) + (-len(g.blob) % 4), "byteLength": len(encoded),
               "byteStride": stride, "count": count, "mode": mode, "filter": filt}
        g.view(encoded)
        g.doc["bufferViews"].pop()  # the blob keeps the bytes; the view that points at them is the compressed one
        v = {"buffer": 1, "byteOffset": fallback_at[0], "byteLength": count * stride,
             "extensions": {"EXT_meshopt_compression": ext}}
        if mode == "ATTRIBUTES":
            v["byteStride"] = stride
        fallback_at[0] += count * stride
        return g._add("bufferViews", v)

    def accessor(view_index, dtype, count, width, normalized=False):
        acc = {"bufferView": view_index, "componentType": COMPONENT[np.dtype(dtype)], "count": count, "type": TYPE[width]}
        return g._add("accessors", acc)

    p_view = view(mo.encode_vertex_buffer(positions), n, 12, "ATTRIBUTES")
    words = _exp_encoded(normals.astype(np.float64))
    n_view = view(mo.encode_vertex_buffer(words.view(np.float32).reshape(n, 3)), n, 12, "ATTRIBUTES", "EXPONENTIAL")
    flat = faces.reshape(-1).astype(index_type)
    size = flat.dtype.itemsize
    encode = mo.encode_index_buffer if index_mode == "TRIANGLES" else mo.encode_index_sequence
    i_view = view(encode(flat.astype(np.uint32), vertex_count=n), len(flat), size, index_mode)
    prim = {"attributes": {"POSITION": accessor(p_view, "float32", n, 3), "NORMAL": accessor(n_view, "float32", n, 3)},
            "indices": accessor(i_view, index_type, len(flat), 1)}
    g.node(mesh=g.mesh(prim))
    doc = g._finished()
    doc["buffers"][1]["byteLength"] = fallback_at[0]
    doc["extensionsUsed"] = ["EXT_meshopt_compression"]
    if required:
        doc["extensionsRequired"] = ["EXT_meshopt_compression"]
    return g.write_glb(path, doc)


def _triangles(faces) -> set:
    """The faces as a set of triangles, each from its smallest corner (index coding may rotate a triangle)."""
    out = set()
    for f in np.asarray(faces):
        k = int(np.argmin(f))
        out.add(tuple(int(x) for x in np.roll(f, -k)))
    return out


@pytest.mark.parametrize("index_mode, index_type", [("TRIANGLES", "uint32"), ("TRIANGLES", "uint16"),
                                                    ("INDICES", "uint16"), ("INDICES", "uint32")])
def test_a_meshopt_file_decodes_to_the_uncompressed_mesh(tmp_path, index_mode, index_type):
    p, f, n = _sphere()
    (part,) = read_parts(str(meshopt_file(tmp_path / "m.glb", p, f, n, index_mode, index_type)))
    np.testing.assert_array_equal(part.positions, p.astype(np.float64))  # the vertex codec is lossless
    assert np.abs(part.normals - n).max() <= 2.0**(EXP - 1) + 1e-7  # the filter's rounding, half a step
    assert _triangles(part.faces) == _triangles(f)
    if index_mode == "INDICES":
        np.testing.assert_array_equal(part.faces, f)  # a sequence keeps the order, corners included


def test_a_broken_meshopt_stream_is_one_line(tmp_path):
    p, f, n = _sphere()
    path = meshopt_file(tmp_path / "m.glb", p, f, n)
    data = bytearray(path.read_bytes())
    at = data.find(b"BIN\0") + 4
    data[at:at + 64] = b"\xff" * 64  # the position stream's header and first bytes
    path.write_bytes(bytes(data))
    with pytest.raises(MeshError, match=r"bufferViews\[0\]'s meshopt data does not decode") as info:
        load_parts(path)
    assert "\n" not in str(info.value)


def test_without_meshoptimizer_a_meshopt_file_is_refused_naming_the_extra(tmp_path, monkeypatch):
    p, f, n = _sphere()
    path = meshopt_file(tmp_path / "m.glb", p, f, n)
    monkeypatch.setitem(sys.modules, "meshoptimizer", None)
    with pytest.raises(MeshError, match=r"meshopt-compressed .*pip install shadeview\[meshopt\]$") as info:
        load_parts(path)
    assert "\n" not in str(info.value)
