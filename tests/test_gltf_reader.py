"""The direct glTF reader, on files built here (tests/gltf_files.py): accessors of every kind, strips
and fans, the scene graph and instancing, materials and texture transforms, extensions, broken files."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from gltf_files import SQUARE, SQUARE_FACES, SQUARE_UV, Gltf, square_file
from shadeview import MeshError
from shadeview.core.errors import ShadeviewWarning
from shadeview.io.loaders import load_parts


def _parts(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a file with nothing to warn of warns of nothing
        return load_parts(path, normals="angle", crease=None, **kw)


def _one(path):
    (part,) = _parts(path)
    return part


@pytest.mark.parametrize("dtype, normalized, scale", [("int8", True, 127), ("uint8", True, 255), ("int16", True, 32767),
                                                      ("uint16", True, 65535), ("int16", False, 1), ("float32", False, 1)])
def test_positions_of_every_component_type(tmp_path, dtype, normalized, scale):
    g = Gltf()
    stored = np.round(SQUARE * (0.5 if normalized else 3) * scale)
    lying = {"min": [9, 9, 9], "max": [-9, -9, -9]}  # an accessor's bounds are not trusted, or read
    prim = {"attributes": {"POSITION": g.accessor(stored, dtype, normalized, **lying)},
            "indices": g.accessor(SQUARE_FACES.reshape(-1), "uint16")}
    g.node(mesh=g.mesh(prim))
    want = stored / scale if normalized else stored
    for path in (g.write_gltf(tmp_path / "q.gltf"), g.write_glb(tmp_path / "q.glb")):
        part = _one(path)
        np.testing.assert_allclose(part.mesh.positions, want, atol=1e-12)
        np.testing.assert_array_equal(part.mesh.faces, SQUARE_FACES)


def test_interleaved_attributes_read_through_their_stride(tmp_path):
    g = Gltf()
    rows = np.concatenate([SQUARE, np.tile([0.0, 0.0, 1.0], (4, 1))], axis=1).astype("f4")  # position, normal
    view = g.view(rows.tobytes(), stride=24)
    g.doc["accessors"] += [{"bufferView": view, "componentType": 5126, "count": 4, "type": "VEC3"},
                           {"bufferView": view, "byteOffset": 12, "componentType": 5126, "count": 4, "type": "VEC3"}]
    g.node(mesh=g.mesh({"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": g.accessor(SQUARE_FACES.reshape(-1), "uint8")}))
    (part,) = load_parts(g.write_glb(tmp_path / "i.glb"), normals="file")
    np.testing.assert_allclose(part.mesh.positions, SQUARE)
    np.testing.assert_allclose(part.mesh.vertex_normals, np.tile([0.0, 0.0, 1.0], (4, 1)))


@pytest.mark.parametrize("with_view", [True, False])
def test_sparse_accessors_substitute_their_values(tmp_path, with_view):
    g = Gltf()
    base = SQUARE if with_view else np.zeros_like(SQUARE)
    moved = {2: [1.0, 2.0, 0.5], 3: [0.0, 1.0, 0.25]} if with_view else {i: SQUARE[i] for i in (1, 2, 3)}
    at = np.array(sorted(moved), "u2")
    sparse = {"count": len(at), "indices": {"bufferView": g.view(at.tobytes()), "componentType": 5123},
              "values": {"bufferView": g.view(np.array([moved[i] for i in at], "f4").tobytes())}}
    acc = g.accessor(base, sparse=sparse)
    if not with_view:
        del g.doc["accessors"][acc]["bufferView"]  # zeros, filled in by the substitution
    g.node(mesh=g.mesh({"attributes": {"POSITION": acc}, "indices": g.accessor(SQUARE_FACES.reshape(-1), "uint32")}))
    want = base.copy()
    for i, v in moved.items():
        want[i] = v
    np.testing.assert_allclose(_one(g.write_gltf(tmp_path / "s.gltf")).mesh.positions, want, atol=1e-7)


def test_a_quantized_file_is_read_not_refused(tmp_path):
    g = Gltf()
    g.doc["extensionsUsed"] = g.doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    prim = {"attributes": {"POSITION": g.accessor(SQUARE * 100, "uint16"),
                           "NORMAL": g.accessor(np.tile([0, 0, 127], (4, 1)), "int8", normalized=True),
                           "TEXCOORD_0": g.accessor(SQUARE_UV * 255, "uint8", normalized=True)},
            "indices": g.accessor(SQUARE_FACES.reshape(-1), "uint16")}
    g.node(mesh=g.mesh(prim), scale=[0.01, 0.01, 0.01])
    (part,) = load_parts(g.write_glb(tmp_path / "q.glb"), normals="file")
    np.testing.assert_allclose(part.mesh.positions, SQUARE, atol=1e-12)
    np.testing.assert_allclose(part.mesh.vertex_normals[:, 2], 1.0)
    np.testing.assert_allclose(part.mesh.uvs, np.c_[SQUARE_UV[:, 0], 1 - SQUARE_UV[:, 1]], atol=1e-12)


def test_triangle_strips_alternate_their_winding_and_fans_turn_about_the_first(tmp_path):
    row = np.array([[x, y, 0.0] for x in range(4) for y in (0, 1)])  # a strip along x, all facing +z
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(row, mode=5)))  # no indices: the vertices in order
    strip = _one(g.write_gltf(tmp_path / "strip.gltf")).mesh
    assert strip.n_faces == 6
    np.testing.assert_allclose(strip.face_normals, np.tile([0.0, 0.0, -1.0], (6, 1)), atol=1e-12)
    disc = np.array([[0.0, 0.0, 0.0]] + [[math.cos(a), math.sin(a), 0.0] for a in np.linspace(0, 5, 6)])
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(disc, np.arange(7), mode=6)))
    fan = _one(g.write_gltf(tmp_path / "fan.gltf")).mesh
    assert fan.n_faces == 5 and (fan.faces == 0).any(axis=1).all()
    np.testing.assert_allclose(fan.face_normals, np.tile([0.0, 0.0, 1.0], (5, 1)), atol=1e-12)


def test_points_and_lines_are_skipped_with_one_warning(tmp_path):
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(SQUARE, SQUARE_FACES), g.primitive(SQUARE, mode=0), g.primitive(SQUARE, mode=1),
                       g.primitive(SQUARE, mode=3)))
    path = g.write_gltf(tmp_path / "mixed.gltf")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        (part,) = load_parts(path)
    assert part.mesh.n_faces == 2
    (w,) = [w for w in caught if issubclass(w.category, ShadeviewWarning)]
    assert "points, lines, line strips" in str(w.message) and "\n" not in str(w.message)
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(SQUARE, mode=2)))
    with pytest.raises(MeshError, match=r"meshes\[0\]\.primitives\[0\] draws line loops, and nothing"):
        load_parts(g.write_gltf(tmp_path / "loop.gltf"))


def _rotation_quaternion(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return [*(axis * math.sin(angle / 2)), math.cos(angle / 2)]


def test_trs_and_matrix_nodes_place_the_same_and_children_follow_parents(tmp_path):
    from shadeview.io.loaders.gltf.scene import local_matrix

    q = _rotation_quaternion((1, 2, 3), 0.8)
    trs = {"translation": [1, 2, 3], "rotation": q, "scale": [2, 1, 0.5]}
    m = local_matrix(trs, "n", "f")
    g = Gltf()
    mesh = g.mesh(g.primitive(SQUARE, SQUARE_FACES))
    child = g.node(root=False, mesh=mesh, translation=[0, 0, 5])
    g.node(children=[child], **trs)
    g.node(mesh=mesh, matrix=m.T.reshape(-1).tolist())
    a, b = _parts(g.write_gltf(tmp_path / "t.gltf"))
    want = SQUARE @ m[:3, :3].T + m[:3, 3]
    np.testing.assert_allclose(b.mesh.positions, want, atol=1e-12)
    np.testing.assert_allclose(a.mesh.positions, want + m[:3, :3] @ [0, 0, 5], atol=1e-12)
    rot = m[:3, :3] / [2, 1, 0.5]
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)  # x, y, z, w read in that order


def test_the_default_scene_else_scene_zero_else_every_root(tmp_path):
    g = Gltf()
    mesh = g.mesh(g.primitive(SQUARE, SQUARE_FACES))
    g.node(mesh=mesh, name="first")
    g.node(root=False, mesh=mesh, name="second")
    g.doc["scenes"].append({"nodes": [1]})
    g.doc["scene"] = 1
    assert [p.name for p in _parts(g.write_gltf(tmp_path / "a.gltf"))] == ["second"]
    del g.doc["scene"]
    assert [p.name for p in _parts(g.write_gltf(tmp_path / "b.gltf"))] == ["first"]
    del g.doc["scenes"]
    assert [p.name for p in _parts(g.write_gltf(tmp_path / "c.gltf"))] == ["first", "second"]


def test_gpu_instancing_gives_one_part_with_its_instances_within_the_face_limit(tmp_path, monkeypatch):
    g = Gltf()
    t = np.array([[0, 0, 0], [3, 0, 0], [0, 4, 0]], float)
    r = np.array([[0, 0, 0, 1], _rotation_quaternion((0, 0, 1), math.pi / 2), [0, 0, 0, 1]], float)
    s = np.array([[1, 1, 1], [1, 1, 1], [2, 2, 2]], float)
    inst = {"attributes": {"TRANSLATION": g.accessor(t), "ROTATION": g.accessor(r), "SCALE": g.accessor(s)}}
    g.doc["extensionsUsed"] = ["EXT_mesh_gpu_instancing"]
    g.node(mesh=g.mesh(g.primitive(SQUARE, SQUARE_FACES)), translation=[0, 0, 1],
           extensions={"EXT_mesh_gpu_instancing": inst})
    path = g.write_glb(tmp_path / "inst.glb")
    (part,) = _parts(path)
    np.testing.assert_allclose(part.mesh.positions, SQUARE, atol=1e-12)  # in the mesh's own frame
    placed = [SQUARE @ m[:3, :3].T + m[:3, 3] for m in part.instances]
    np.testing.assert_allclose(placed[0], SQUARE + [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(placed[1], SQUARE[:, [1, 0, 2]] * [-1, 1, 1] + [3, 0, 1], atol=1e-12)
    np.testing.assert_allclose(placed[2], SQUARE * 2 + [0, 4, 1], atol=1e-12)
    monkeypatch.setenv("SHADEVIEW_MAX_FACES", "5")
    with pytest.raises(MeshError, match="6 triangles exceed the limit of 5"):
        load_parts(path)


def _textured(tmp_path, info, uv1=None, **material):
    g = Gltf()
    info = {"index": g.picture((200, 30, 40)), **info}
    extra = {} if uv1 is None else {"TEXCOORD_1": uv1}
    g.node(mesh=g.mesh({**g.primitive(SQUARE, SQUARE_FACES, TEXCOORD_0=SQUARE_UV, **extra), "material": 0}))
    g.material(pbrMetallicRoughness={"baseColorTexture": info, "metallicFactor": 0.0}, **material)
    return _one(g.write_glb(tmp_path / "tex.glb"))


def test_the_base_colour_texture_reads_the_set_its_texcoord_names(tmp_path):
    uv1 = SQUARE_UV * 0.5 + 0.25
    part = _textured(tmp_path, {"texCoord": 1}, uv1=uv1)
    assert tuple(part.texture.image[0, 0]) == (200, 30, 40)  # an image by bufferView, in the GLB's BIN chunk
    np.testing.assert_allclose(part.mesh.uvs, np.c_[uv1[:, 0], 1 - uv1[:, 1]], atol=1e-7)


def test_khr_texture_transform_moves_the_uvs_as_the_extension_defines(tmp_path):
    r = 0.3
    transform = {"offset": [0.1, 0.2], "rotation": r, "scale": [2.0, 3.0]}
    part = _textured(tmp_path, {"extensions": {"KHR_texture_transform": transform}})
    u, v = SQUARE_UV[:, 0] * 2.0, SQUARE_UV[:, 1] * 3.0
    want = np.c_[math.cos(r) * u + math.sin(r) * v + 0.1, -math.sin(r) * u + math.cos(r) * v + 0.2]
    np.testing.assert_allclose(part.mesh.uvs, np.c_[want[:, 0], 1 - want[:, 1]], atol=1e-7)
    uv1 = SQUARE_UV[::-1].copy()
    part = _textured(tmp_path, {"extensions": {"KHR_texture_transform": {"texCoord": 1}}}, uv1=uv1)
    np.testing.assert_allclose(part.mesh.uvs, np.c_[uv1[:, 0], 1 - uv1[:, 1]], atol=1e-7)


def test_emission_unlit_and_double_sided(tmp_path):
    g = Gltf()
    g.doc["extensionsUsed"] = ["KHR_materials_emissive_strength", "KHR_materials_unlit"]
    mesh_a = g.mesh({**g.primitive(SQUARE, SQUARE_FACES), "material": 0})
    mesh_b = g.mesh({**g.primitive(SQUARE, SQUARE_FACES), "material": 1})
    g.node(mesh=mesh_a, name="a")
    g.node(mesh=mesh_b, name="b")
    g.material(emissiveFactor=[0.5, 0.25, 1.0], doubleSided=True,
               extensions={"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}})
    # metallicFactor left at its default of 1: an unlit material still shows its base colour (UnlitTest)
    g.material(extensions={"KHR_materials_unlit": {}}, pbrMetallicRoughness={"baseColorFactor": [0.8, 0.4, 0.2, 1]})
    a, b = _parts(g.write_gltf(tmp_path / "e.gltf"))
    assert a.material.ke == (2.0, 1.0, 4.0) and a.material.double_sided is True and not a.material.unlit
    assert b.material.ke == (0.0, 0.0, 0.0) and b.material.double_sided is False and b.material.unlit
    np.testing.assert_allclose(b.material.kd, np.round(np.array([0.8, 0.4, 0.2]) * 255) / 255)


def test_an_emissive_texture_is_the_emission_map_on_the_parts_uvs(tmp_path):
    glow = np.random.default_rng(5).integers(0, 256, (6, 8, 3), dtype=np.uint8)
    g = square_file(TEXCOORD_0=SQUARE_UV)
    g.doc["meshes"][0]["primitives"][0]["material"] = 0
    g.material(emissiveFactor=[1.0, 0.5, 0.25], emissiveTexture={"index": g.picture(glow)})
    (part,) = _parts(g.write_gltf(tmp_path / "g.gltf"))
    np.testing.assert_array_equal(part.emission_map.image, glow)
    assert part.material.ke == (1.0, 0.5, 0.25)


def test_extensions_required_are_refused_unless_known_and_ignored_ones_warn_once(tmp_path):
    g = square_file()
    # A required material layer the loader lacks: drawn without it (as three.js does), in one warning saying so.
    g.doc["extensionsRequired"] = ["KHR_materials_anisotropy", "KHR_materials_variants"]
    g.doc["extensionsUsed"] = ["KHR_materials_anisotropy", "KHR_materials_variants", "KHR_materials_iridescence"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        (part,) = load_parts(g.write_gltf(tmp_path / "r.gltf"))
    asked, used = [str(w.message) for w in caught if issubclass(w.category, ShadeviewWarning)]
    assert "requires KHR_materials_anisotropy, KHR_materials_variants, which the loader does not implement" in asked
    assert "KHR_materials_anisotropy: an isotropic lobe" in asked
    assert used.endswith("renders without the glTF extensions KHR_materials_iridescence (see the README's extension table)")
    assert len(part.mesh.faces) == 2
    g.doc["extensionsRequired"] = ["VENDOR_made_up"]
    with pytest.raises(MeshError, match="needs VENDOR_made_up"):
        load_parts(g.write_gltf(tmp_path / "r.gltf"))
    del g.doc["extensionsRequired"]
    g.doc["extensionsUsed"] = ["EXT_lights_image_based", "KHR_materials_iridescence", "KHR_texture_transform"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_parts(g.write_gltf(tmp_path / "u.gltf"))
    (w,) = [str(w.message) for w in caught if issubclass(w.category, ShadeviewWarning)]
    assert "EXT_lights_image_based, KHR_materials_iridescence" in w and "KHR_texture_transform" not in w


def test_every_extension_of_the_table_is_on_the_shading_page():
    """The hand-written table of docs/shading.md ("glTF extensions", once the README's) lists every extension
    with its status (the reference page's table is generated from EXTENSIONS as the site builds)."""
    from pathlib import Path

    from shadeview.io.loaders.gltf.extensions import EXTENSIONS

    text = (Path(__file__).resolve().parent.parent / "docs" / "shading.md").read_text()
    text = text[text.index("## glTF extensions"):]
    for name, (status, _, _) in EXTENSIONS.items():
        assert f"| `{name}` | {status} |" in text, name


BROKEN = {
    "past its view": (lambda d: d["accessors"][0].update(count=40), r"accessors\[0\] reads past the end of its bufferView"),
    "view past its buffer": (lambda d: d["bufferViews"][0].update(byteLength=10**6), "reads past the end of its buffer"),
    "a string count": (lambda d: d["accessors"][0].update(count="4"), r"accessors\[0\]\.count must be a whole number"),
    "an unknown type": (lambda d: d["accessors"][0].update(componentType=5130), "which glTF does not define"),
    "no such accessor": (lambda d: d["meshes"][0]["primitives"][0].update(indices=99), r"names accessors\[99\]"),
    "no such node": (lambda d: d["scenes"][0]["nodes"].append(5), r"node 5, which the file does not hold"),
    "a cycle": (lambda d: d["nodes"][0].update(children=[0]), "reached twice"),
    "a short matrix": (lambda d: d["nodes"][0].update(matrix=[1, 0, 0]), "matrix must hold 16 numbers"),
    "primitives not a list": (lambda d: d["meshes"][0].update(primitives={}), "primitives must be a list"),
    "a huge count": (lambda d: d["accessors"][0].update(count=10**12), "past the limit"),
    "a missing buffer": (lambda d: d["buffers"].append({"byteLength": 4, "uri": "gone.bin"}),
                         r"buffers\[1\] names gone.bin, which is not beside the file"),
    "a bad mode": (lambda d: d["meshes"][0]["primitives"][0].update(mode=9), "mode 9"),
    "a string in the scale": (lambda d: d["nodes"][0].update(scale=["x", 1, 1]), "malformed glTF"),
    "nodes not a list": (lambda d: d.update(nodes=3), "malformed glTF"),
    "a list for a mesh": (lambda d: d["nodes"][0].update(mesh=[0]), "malformed glTF"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_broken_files_end_in_one_line(tmp_path, case):
    edit, words = BROKEN[case]
    g = square_file()
    doc = g._finished()
    edit(doc)
    path = g.write_gltf(tmp_path / "broken.gltf", doc)
    with pytest.raises(MeshError, match=words) as info:
        load_parts(path)
    assert str(info.value).startswith(str(path)) and "\n" not in str(info.value)


def test_out_of_range_indices_and_nan_positions_end_in_one_line(tmp_path):
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(SQUARE, [[0, 1, 7]])))
    with pytest.raises(MeshError, match="face index out of range"):
        load_parts(g.write_gltf(tmp_path / "i.gltf"))
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(np.where(SQUARE == 1, np.nan, SQUARE), SQUARE_FACES)))
    with pytest.raises(MeshError, match="NaN or Inf in the vertex coordinates"):
        load_parts(g.write_gltf(tmp_path / "n.gltf"))
    (tmp_path / "j.gltf").write_text(json.dumps({"asset": {"version": "2.0"}, "meshes": 3}))
    with pytest.raises(MeshError, match="holds no meshes"):
        load_parts(tmp_path / "j.gltf")


def test_pictures_by_data_uri_and_by_percent_encoded_name(tmp_path):
    import base64
    import io

    from PIL import Image

    g = Gltf()
    g.node(mesh=g.mesh({**g.primitive(SQUARE, SQUARE_FACES, TEXCOORD_0=SQUARE_UV), "material": 0}))
    g.material(pbrMetallicRoughness={"baseColorTexture": {"index": 0}})
    out = io.BytesIO()
    Image.fromarray(np.full((2, 2, 3), (10, 220, 30), np.uint8)).save(out, format="PNG")
    g.doc["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(out.getvalue()).decode()}]
    g.doc["textures"] = [{"source": 0}]
    assert tuple(_one(g.write_gltf(tmp_path / "d.gltf")).texture.image[0, 0]) == (10, 220, 30)
    (tmp_path / "a b.png").write_bytes(out.getvalue())
    g.doc["images"] = [{"uri": "a%20b.png"}]
    assert tuple(_one(g.write_gltf(tmp_path / "p.gltf")).texture.image[0, 0]) == (10, 220, 30)


def test_a_webp_texture_is_read_and_its_fallback_used_where_it_is_not(tmp_path):
    import io

    from PIL import Image

    g = Gltf()
    g.doc["extensionsUsed"] = g.doc["extensionsRequired"] = ["EXT_texture_webp"]
    g.node(mesh=g.mesh({**g.primitive(SQUARE, SQUARE_FACES, TEXCOORD_0=SQUARE_UV), "material": 0}))
    g.material(pbrMetallicRoughness={"baseColorTexture": {"index": g.picture((1, 2, 3))}})
    out = io.BytesIO()
    Image.fromarray(np.full((2, 2, 3), (0, 255, 0), np.uint8)).save(out, format="WEBP", lossless=True)
    g.doc["images"].append({"bufferView": g.view(out.getvalue()), "mimeType": "image/webp"})
    g.doc["textures"][0]["extensions"] = {"EXT_texture_webp": {"source": 1}}
    assert tuple(_one(g.write_glb(tmp_path / "w.glb")).texture.image[0, 0]) == (0, 255, 0)
    g.doc["images"][1] = {"uri": "data:image/webp;base64,AAAA"}  # undecodable: the PNG it falls back on
    assert tuple(_one(g.write_glb(tmp_path / "f.glb")).texture.image[0, 0]) == (1, 2, 3)


def test_an_ignored_extension_renders_with_one_warning_line(tmp_path):
    import subprocess
    import sys

    g = square_file()
    g.doc["extensionsUsed"] = ["KHR_materials_anisotropy", "EXT_lights_image_based"]
    path = g.write_glb(tmp_path / "coat.glb")
    r = subprocess.run([sys.executable, "-m", "shadeview", "render", str(path), "-o", "out.png", "--size", "32x32"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    (line,) = [x for x in r.stderr.splitlines() if x.strip()]
    assert line.startswith("shadeview: warning: ") and "EXT_lights_image_based, KHR_materials_anisotropy" in line
    assert (tmp_path / "out.png").exists()
