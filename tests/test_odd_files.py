"""A corpus of odd files, written here: each either renders right or is refused
with one line in shadeview's own words, exit code 2 and no output file; never
an exit 0 with an empty picture, never a message from inside trimesh."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
import trimesh

from shadeview import MeshError, load_mesh


def _gltf_files(folder, edit=None, name="model.gltf"):
    """A box as .gltf with its .bin buffers, the JSON changed by ``edit``."""
    files = trimesh.Scene([trimesh.creation.box()]).export(file_type="gltf")
    doc = json.loads(files.pop("model.gltf"))
    if edit:
        edit(doc)
    for fname, data in files.items():
        (folder / fname).write_bytes(data)
    path = folder / name
    path.write_text(json.dumps(doc))
    return path


def _run(*args, cwd):
    return subprocess.run([sys.executable, "-m", "shadeview", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=120)


def _not_draco(doc):
    """The box's primitive marked Draco-compressed, its accessors emptied, its named stream the plain data."""
    prim = doc["meshes"][0]["primitives"][0]
    for index in [*prim["attributes"].values(), prim["indices"]]:
        doc["accessors"][index].pop("bufferView", None)
    prim["extensions"] = {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}
    doc.update(extensionsRequired=["KHR_draco_mesh_compression"], extensionsUsed=["KHR_draco_mesh_compression"])


REFUSED = {
    "gltf-1.0": (lambda d: d["asset"].update(version="1.0"), "glTF 1.0 is not supported"),
    "draco": (lambda d: _not_draco(d), "Draco"),  # no Draco stream where one is named (or no DracoPy to read it)
    "meshopt": (lambda d: d.update(extensionsRequired=["KHR_meshopt_compression"]), "needs KHR_meshopt_compression"),
    "unused-meshes": (lambda d: [n.pop("mesh", None) for n in d["nodes"]], "no node uses the file's meshes"),
    "lines": (lambda d: d["meshes"][0]["primitives"][0].update(mode=1), "draws lines"),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_gltf_files_the_loader_cannot_show_are_refused_in_its_words(tmp_path, case):
    edit, words = REFUSED[case]
    path = _gltf_files(tmp_path, edit)
    with pytest.raises(MeshError, match="^" + str(path).replace(".", r"\.") + ": ") as info:
        load_mesh(path)
    assert words in str(info.value) and "\n" not in str(info.value)
    r = _run("render", path, "-o", "out.png", cwd=tmp_path)
    assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out.png").exists()


@pytest.mark.parametrize("mode, faces", [(5, 34), (6, 34)])
def test_gltf_strips_and_fans_are_triangulated_not_refused(tmp_path, mode, faces):
    # Once refused, when trimesh read glTF; the direct reader triangulates them (tests/test_gltf_reader.py).
    path = _gltf_files(tmp_path, lambda d: d["meshes"][0]["primitives"][0].update(mode=mode))
    assert load_mesh(path, crease=None).n_faces == faces


def test_a_gltf_requiring_mesh_quantization_loads(tmp_path):
    # Once refused: the extension is only accessor types, which the direct reader reads.
    path = _gltf_files(tmp_path, lambda d: d.update(extensionsRequired=["KHR_mesh_quantization"],
                                                     extensionsUsed=["KHR_mesh_quantization"]))
    assert load_mesh(path).n_faces == 12


def test_a_missing_buffer_file_is_named(tmp_path):
    path = _gltf_files(tmp_path)
    os.remove(tmp_path / "gltf_buffer_1.bin")
    with pytest.raises(MeshError, match=r"buffers\[1\] names gltf_buffer_1.bin, which is not beside the file"):
        load_mesh(path)


def test_a_plain_gltf_with_its_buffers_loads(tmp_path):
    assert load_mesh(_gltf_files(tmp_path)).n_faces == 12


@pytest.mark.parametrize("data", [b"glTF\x02\x00\x00\x00", b"glTF\x01\x00\x00\x00" + b"\0" * 20, b"not json at all",
                                  b'{"asset": {"version": "2.0"}}', b"[1, 2, 3]"])
def test_broken_gltf_bytes_give_one_line(tmp_path, data):
    path = tmp_path / ("x.glb" if data.startswith(b"glTF") else "x.gltf")
    path.write_bytes(data)
    with pytest.raises(MeshError) as info:
        load_mesh(path)
    text = str(info.value)
    assert text.startswith(str(path)) and "\n" not in text
    for inside in ("local variable", "KeyError", "Traceback", "'uri'", "accessors"):
        assert inside not in text


def test_a_file_whose_faces_all_have_zero_area_is_refused(tmp_path):
    path = tmp_path / "flat.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n")
    with pytest.raises(MeshError, match="all 2 faces have zero area"):
        load_mesh(path)
    r = _run("render", path, "-o", "out.png", cwd=tmp_path)
    assert r.returncode == 2 and "zero area" in r.stderr and not (tmp_path / "out.png").exists()


def test_an_obj_with_a_latin1_material_name_loads(tmp_path):
    (tmp_path / "m.mtl").write_bytes("newmtl caf\xe9\nKd 0.8 0.2 0.1\n".encode("latin-1"))
    (tmp_path / "latin1.obj").write_bytes(
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl caf\xe9\nf 1 2 3\n".encode("latin-1"))
    m = load_mesh(tmp_path / "latin1.obj")
    assert m.n_faces == 1


def test_trimesh_failures_are_reworded(tmp_path):
    path = tmp_path / "broken.glb"
    good = trimesh.Scene([trimesh.creation.box()]).export(file_type="glb")
    path.write_bytes(good[: len(good) // 2])  # the JSON chunk whole, the binary one cut short
    with pytest.raises(MeshError) as info:
        load_mesh(path)
    text = str(info.value)
    assert "\n" not in text and text.startswith(str(path))
