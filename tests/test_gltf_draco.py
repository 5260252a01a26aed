"""KHR_draco_mesh_compression on files the tests compress themselves with DracoPy, at stated quantization:
positions, normals, texture coordinates and colours found by their Draco unique ids, equal to the
uncompressed mesh within the quantization's error; without DracoPy, a one-line refusal naming the extra."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from gltf_files import COMPONENT, TYPE, Gltf
from shadeview import RenderSettings, Scene, make_primitive
from shadeview.core.errors import MeshError
from shadeview.io.loaders import load_parts
from shadeview.io.loaders.gltf import read_parts

DracoPy = pytest.importorskip("DracoPy")

# The quantization the test's files are compressed at, and the error each admits (Draco quantizes a value
# to a grid of 2^bits − 1 steps over the attribute's range and rounds, so within half a step, plus float32's
# rounding of the result): positions and texture coordinates by that, normals in angle (Draco's octahedral
# grid over [-1, 1]², twice its step, 180°/(2^bits − 1), as a bound: measured 0.214° at 10 bits).
POSITION_BITS, NORMAL_BITS, UV_BITS = 14, 10, 12
NORMAL_DEGREES = 2 * 180.0 / (2**NORMAL_BITS - 1)
DRACO_TYPES = {"POSITION": 0, "NORMAL": 1, "COLOR_0": 2, "TEXCOORD_0": 3}  # draco::GeometryAttribute::Type


def _half_step(values, bits):
    span = float((values.max(axis=0) - values.min(axis=0)).max())
    return span / (2**bits - 1) / 2 + float(np.abs(values).max()) * 2.0**-23


def _sphere():
    s = make_primitive("icosphere", subdivisions=3, normals="exact")
    p, n = s.positions, s.vertex_normals
    uv = np.column_stack([np.arctan2(p[:, 2], p[:, 0]) / (2 * np.pi) + 0.5, np.arccos(np.clip(p[:, 1], -1, 1)) / np.pi])
    rgb = (np.random.default_rng(3).random((len(p), 3)) * 255).astype(np.uint8)
    return p, s.faces, n, uv, rgb


def _declared(g: Gltf, values: np.ndarray, dtype: str, normalized=False) -> int:
    """An accessor with no data of its own: its count, type and component type, as a Draco primitive's are."""
    a = np.asarray(values).reshape(len(values), -1)
    acc = {"componentType": COMPONENT[np.dtype(dtype)], "count": len(a), "type": TYPE[a.shape[1]]}
    if normalized:
        acc["normalized"] = True
    return g._add("accessors", acc)


def draco_file(path, positions, faces, normals=None, uvs=None, rgb=None, fallback=False, ids=None):
    """A glTF of one primitive compressed with DracoPy at the stated bits, its attribute map read off the
    decoded mesh (unique id per attribute type) unless ``ids`` is given; ``fallback``: the accessors also
    keep the uncompressed data."""
    data = DracoPy.encode(positions, faces, quantization_bits=POSITION_BITS, preserve_order=True,
                          normals=normals, normal_quantization_bits=NORMAL_BITS, tex_coord=uvs,
                          tex_coord_quantization_bits=UV_BITS, colors=rgb)
    by_type = {a["attribute_type"]: a["unique_id"] for a in DracoPy.decode(data).attributes}
    g = Gltf()
    add = g.accessor if fallback else (lambda v, dtype="float32", normalized=False: _declared(g, v, dtype, normalized))
    prim = {"attributes": {"POSITION": add(positions)}, "indices": add(np.asarray(faces).reshape(-1), "uint32")}
    for name, values, dtype in (("NORMAL", normals, "float32"), ("TEXCOORD_0", uvs, "float32"),
                                ("COLOR_0", rgb, "uint8")):
        if values is not None:
            prim["attributes"][name] = add(values, dtype, normalized=dtype == "uint8")
    ext = {"bufferView": g.view(data),
           "attributes": ids or {k: by_type[DRACO_TYPES[k]] for k in prim["attributes"]}}
    prim["extensions"] = {"KHR_draco_mesh_compression": ext}
    g.node(mesh=g.mesh(prim))
    g.doc["extensionsUsed"] = ["KHR_draco_mesh_compression"]
    if not fallback:
        g.doc["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    return g.write_glb(path)


def plain_file(path, positions, faces, normals, uvs, rgb):
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(positions, faces, NORMAL=normals, TEXCOORD_0=uvs,
                                   COLOR_0=g.accessor(rgb, "uint8", normalized=True))))
    return g.write_glb(path)


def test_a_draco_file_equals_the_uncompressed_mesh_within_its_quantization(tmp_path):
    p, f, n, uv, rgb = _sphere()
    (draco,) = read_parts(str(draco_file(tmp_path / "d.glb", p, f, n, uv, rgb)))
    (plain,) = read_parts(str(plain_file(tmp_path / "p.glb", p, f, n, uv, rgb)))
    np.testing.assert_array_equal(draco.faces, plain.faces)
    assert np.abs(draco.positions - plain.positions).max() <= _half_step(p, POSITION_BITS)
    assert np.abs(draco.uvs - plain.uvs).max() <= _half_step(uv, UV_BITS)
    cos = (draco.normals * plain.normals).sum(axis=1) / np.linalg.norm(draco.normals, axis=1)
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() <= NORMAL_DEGREES
    np.testing.assert_array_equal(draco.colors, plain.colors)  # 8-bit colours: stored losslessly
    assert np.abs(draco.positions - plain.positions).max() > 0  # quantized indeed: the data came from Draco


def test_a_draco_file_renders_as_the_uncompressed_one(tmp_path, renderer):
    p, f, n, uv, rgb = _sphere()
    size = RenderSettings(width=64, height=64)
    scenes = [Scene.from_mesh(path).replace(render=size) for path in (
        draco_file(tmp_path / "d.glb", p, f, n, uv, rgb), plain_file(tmp_path / "p.glb", p, f, n, uv, rgb))]
    a, b = (renderer.render(s, "phong") for s in scenes)
    assert np.abs(a - b).mean() < 2e-3 and np.abs(a - b).max() < 0.1  # the quantization's shift alone


def test_the_attributes_are_found_by_unique_id_not_by_order(tmp_path):
    p, f, n, uv, rgb = _sphere()
    path = draco_file(tmp_path / "d.glb", p, f, n, uv, rgb)
    ids = {a["attribute_type"]: a["unique_id"] for a in DracoPy.decode(DracoPy.encode(
        p, f, normals=n, tex_coord=uv, colors=rgb)).attributes}
    assert ids[DRACO_TYPES["POSITION"]] == 3  # DracoPy numbers the position last: read by order, 0 is the colours
    (part,) = read_parts(str(path))
    assert np.abs(part.positions - p).max() <= _half_step(p, POSITION_BITS)
    np.testing.assert_array_equal(part.colors, rgb / 255.0)


def test_a_broken_draco_stream_is_one_line(tmp_path):
    p, f, *_ = _sphere()
    path = draco_file(tmp_path / "d.glb", p, f)
    data = bytearray(path.read_bytes())
    start = data.find(b"DRACO")
    data[start:start + 5] = b"XXXXX"
    path.write_bytes(bytes(data))
    with pytest.raises(MeshError, match=r"primitives\[0\]'s Draco data does not decode") as info:
        load_parts(path)
    assert "\n" not in str(info.value)


def test_without_dracopy_a_draco_file_is_refused_naming_the_extra(tmp_path, monkeypatch):
    p, f, *_ = _sphere()
    path = draco_file(tmp_path / "d.glb", p, f)
    monkeypatch.setitem(sys.modules, "DracoPy", None)  # import DracoPy now raises ImportError
    with pytest.raises(MeshError, match=r"Draco-compressed .*needs DracoPy: pip install shadeview\[draco\]$") as info:
        load_parts(path)
    assert "\n" not in str(info.value)
    # A file that keeps the uncompressed fallback is read from it.
    (part,) = load_parts(draco_file(tmp_path / "f.glb", p, f, fallback=True))
    assert part.mesh.n_faces == len(f)
    code = ("import sys; sys.modules['DracoPy'] = None; from shadeview.cli import main; "
            f"sys.exit(main(['render', {str(path)!r}, '-o', 'x.png']))")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1
    assert "pip install shadeview[draco]" in done.stderr and not (tmp_path / "x.png").exists()
