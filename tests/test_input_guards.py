"""Every local input gets one line, never a traceback or a hang (issue 19, item 5): deeply nested scene files
and manifests, pictures too large to decode, FIFOs and devices where a file is expected, and files a model
names outside its own folder. Each case runs the real command line in a fresh process, with a timeout, so a
regression fails instead of hanging the suite."""

from __future__ import annotations

import os
import struct
import subprocess
import sys
import zlib

import pytest

from conftest import ROOT

CUBE = ROOT / "meshes" / "cube.obj"
# A textured quad: the smallest OBJ that names a material library and a picture.
QUAD = """mtllib {mtl}
usemtl m
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
f 1/1 2/2 3/3
f 1/1 3/3 4/4
"""


def run(*args, cwd, timeout=60):
    return subprocess.run([sys.executable, "-m", "shadeview", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout, stdin=subprocess.DEVNULL)


def one_line(r, text, code=2):
    assert r.returncode == code, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert text in r.stderr, r.stderr


def render(tmp_path, source, *extra, timeout=60):
    return run("render", source, "-o", tmp_path / "out.png", "--size", "32x32", *extra, cwd=tmp_path, timeout=timeout)


def png_header(path, width, height):
    """A PNG whose header claims width × height, with one tiny compressed row: Pillow reads the size from the
    header alone, so the file costs a few bytes however large it claims to be."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 16))
                     + chunk(b"IEND", b""))
    return path


def small_png(path):
    from PIL import Image

    Image.new("RGB", (4, 4), (200, 100, 50)).save(path)
    return path


# --- nesting depth ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".toml", ".json"])
@pytest.mark.parametrize("depth", [40, 5000])
def test_a_deeply_nested_scene_is_one_line(tmp_path, suffix, depth):
    scene = tmp_path / f"deep{suffix}"
    nested = "[" * depth + "]" * depth
    scene.write_text(f'{{"mesh": {{"path": "{CUBE}"}}, "x": {nested}}}' if suffix == ".json"
                     else f'x = {nested}\n[mesh]\npath = "{CUBE}"\n')
    one_line(render(tmp_path, scene), "nested deeper than")


def test_a_deeply_nested_manifest_is_one_line(tmp_path):
    manifest = tmp_path / "batch.json"
    manifest.write_text('{"scene": "s.toml", "out": "o", "sweep": ' + "[" * 5000 + "]" * 5000 + "}")
    one_line(run("batch", manifest, cwd=tmp_path), "nested deeper than")


def test_a_scene_nested_as_deep_as_its_keys_need_loads(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(f'[[objects]]\nmesh = {{ path = "{CUBE}", transform = [[1, 0, 0, 0], [0, 1, 0, 0], '
                     '[0, 0, 1, 0], [0, 0, 0, 1]] }\n')
    r = render(tmp_path, scene)
    assert r.returncode == 0, r.stderr


# --- pictures too large to decode ----------------------------------------------------------------------------


def textured_obj(tmp_path, picture_line="map_Kd pic.png", folder=None):
    folder = folder or tmp_path
    (folder / "m.mtl").write_text(f"newmtl m\nKd 1 1 1\n{picture_line}\n")
    obj = folder / "quad.obj"
    obj.write_text(QUAD.format(mtl="m.mtl"))
    return obj


@pytest.mark.parametrize("side", [30000, 12000])
@pytest.mark.parametrize("how", ["scene", "mtl", "mtl_options", "gltf"])
def test_a_huge_picture_is_refused_from_its_header(tmp_path, side, how):
    png_header(tmp_path / "pic.png", side, side)
    if how == "scene":
        source = tmp_path / "s.toml"
        source.write_text('[[objects]]\nmesh = { primitive = "plane" }\ntexture = "pic.png"\n')
    elif how == "gltf":
        source, _ = _gltf_with_picture(tmp_path, "pic.png")
    else:
        source = textured_obj(tmp_path, "map_Kd -clamp on pic.png" if how == "mtl_options" else "map_Kd pic.png")
    r = render(tmp_path, source, timeout=60)
    one_line(r, f"{side}×{side}")
    assert "pic.png" in r.stderr and "SHADEVIEW_MAX_PICTURE_PIXELS" in r.stderr


def _gltf_with_picture(tmp_path, uri, buffer_uri=None):
    import base64
    import json

    import numpy as np

    pos = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], np.float32).tobytes()
    uv = np.array([[0, 0], [1, 0], [1, 1]], np.float32).tobytes()
    blob = pos + uv
    data = buffer_uri or "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
           "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
           "textures": [{"source": 0}], "images": [{"uri": uri}],
           "buffers": [{"byteLength": len(blob), "uri": data}],
           "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                          "min": [0, 0, 0], "max": [1, 1, 0]},
                         {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}]}
    path = tmp_path / "model.gltf"
    path.write_text(json.dumps(doc))
    return path, blob


def test_the_pixel_limit_is_read_from_the_environment(tmp_path):
    small_png(tmp_path / "pic.png")
    obj = textured_obj(tmp_path)
    r = subprocess.run([sys.executable, "-m", "shadeview", "render", obj, "-o", tmp_path / "o.png", "--size", "32x32"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL,
                       env={**os.environ, "SHADEVIEW_MAX_PICTURE_PIXELS": "15"})
    one_line(r, "4×4, past the limits")
    assert "15 pixels in all" in r.stderr


def test_a_picture_within_the_limits_still_loads(tmp_path):
    small_png(tmp_path / "pic.png")
    r = render(tmp_path, textured_obj(tmp_path))
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr


# --- only regular files ---------------------------------------------------------------------------------------


def _fifo(path):
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("what", ["mesh", "scene", "mtllib", "map_Kd", "map_Kd_options", "norm", "texture",
                                  "gltf_buffer", "gltf_image"])
def test_a_fifo_where_a_file_is_expected_is_one_line_not_a_hang(tmp_path, what):
    fifo = _fifo(tmp_path / ("f.png" if what in ("map_Kd", "map_Kd_options", "norm", "texture", "gltf_image")
                             else "f.mtl" if what == "mtllib" else "f.bin" if what == "gltf_buffer"
                             else "f.toml" if what == "scene" else "f.obj"))
    if what in ("mesh", "scene"):
        source = fifo
    elif what == "mtllib":
        source = tmp_path / "quad.obj"
        source.write_text(QUAD.format(mtl="f.mtl"))
    elif what == "texture":
        source = tmp_path / "s.toml"
        source.write_text('[[objects]]\nmesh = { primitive = "plane" }\ntexture = "f.png"\n')
    elif what.startswith("gltf"):
        source, _ = _gltf_with_picture(tmp_path, "f.png" if what == "gltf_image" else "pic.png",
                                     "f.bin" if what == "gltf_buffer" else None)
        small_png(tmp_path / "pic.png")
    else:
        line = {"map_Kd": "map_Kd f.png", "map_Kd_options": "map_Kd -clamp on f.png", "norm": "norm f.png"}[what]
        source = textured_obj(tmp_path, line)
    r = render(tmp_path, source, timeout=20)  # a read of the FIFO would wait for ever: the timeout fails it
    one_line(r, "not a regular file")
    assert "f." in r.stderr


def test_dev_stdin_as_a_material_library_is_one_line(tmp_path):
    obj = tmp_path / "quad.obj"
    obj.write_text(QUAD.format(mtl="/dev/stdin"))
    proc = subprocess.Popen([sys.executable, "-m", "shadeview", "render", obj, "-o", tmp_path / "o.png", "--size",
                             "32x32"], cwd=tmp_path, stdin=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _, err = proc.communicate(timeout=20)  # stdin held open and empty: a read of it would wait for ever
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1 and "/dev/stdin" in err, err


# --- files a model names, held to its folder ------------------------------------------------------------------


@pytest.mark.parametrize("what", ["mtllib", "map_Kd", "map_Kd_options", "norm", "gltf_image", "gltf_buffer"])
def test_a_file_outside_the_models_folder_is_refused_naming_it(tmp_path, what):
    model_dir = tmp_path / "model"
    model_dir.mkdir()
    outside = small_png(tmp_path / "outside.png")
    (tmp_path / "outside.mtl").write_text("newmtl m\nKd 1 0 0\n")
    if what == "mtllib":
        source = model_dir / "quad.obj"
        source.write_text(QUAD.format(mtl="../outside.mtl"))
        named = "../outside.mtl"
    elif what.startswith("gltf"):
        if what == "gltf_image":
            source, _ = _gltf_with_picture(model_dir, str(outside))
            named = str(outside)
        else:
            _, blob = _gltf_with_picture(model_dir, "x.png")
            (tmp_path / "outside.bin").write_bytes(blob)
            source, _ = _gltf_with_picture(model_dir, "x.png", "../outside.bin")
            named = "../outside.bin"
    else:
        line = {"map_Kd": "map_Kd ../outside.png", "map_Kd_options": "map_Kd -clamp on ../outside.png",
                "norm": "norm ../outside.png"}[what]
        source = textured_obj(tmp_path, line, folder=model_dir)
        named = "../outside.png"
    r = render(tmp_path, source)
    one_line(r, "outside the model's folder")
    assert named in r.stderr


def test_etc_passwd_as_a_material_library_is_refused_unread(tmp_path):
    obj = tmp_path / "quad.obj"
    obj.write_text(QUAD.format(mtl="/etc/passwd"))
    one_line(render(tmp_path, obj), "/etc/passwd: outside the model's folder")


def test_a_scene_allows_a_folder_explicitly(tmp_path):
    model_dir, shared = tmp_path / "model", tmp_path / "textures"
    model_dir.mkdir()
    shared.mkdir()
    small_png(shared / "pic.png")
    textured_obj(tmp_path, "map_Kd ../textures/pic.png", folder=model_dir)
    scene = tmp_path / "s.toml"
    scene.write_text('[mesh]\npath = "model/quad.obj"\n')
    one_line(render(tmp_path, scene), "outside the model's folder")
    scene.write_text('[mesh]\npath = "model/quad.obj"\nfolders = ["textures"]\n')
    r = render(tmp_path, scene)
    assert r.returncode == 0 and "Traceback" not in r.stderr and "warning" not in r.stderr, r.stderr
    scene.write_text('[[objects]]\nmesh = { path = "model/quad.obj", folders = ["textures"] }\n')
    r = render(tmp_path, scene)
    assert r.returncode == 0 and "warning" not in r.stderr, r.stderr
    scene.write_text('[mesh]\npath = "model/quad.obj"\nfolders = "textures"\n')
    one_line(render(tmp_path, scene), "mesh.folders")


def test_a_subfolder_of_the_models_folder_is_inside(tmp_path):
    (tmp_path / "tex").mkdir()
    small_png(tmp_path / "tex" / "pic.png")
    r = render(tmp_path, textured_obj(tmp_path, "map_Kd tex/pic.png"))
    assert r.returncode == 0 and "warning" not in r.stderr, r.stderr


def test_a_link_inside_the_folder_that_leads_out_is_outside(tmp_path):
    model_dir = tmp_path / "model"
    model_dir.mkdir()
    small_png(tmp_path / "outside.png")
    os.symlink(tmp_path / "outside.png", model_dir / "pic.png")
    one_line(render(tmp_path, textured_obj(tmp_path, "map_Kd pic.png", folder=model_dir)), "outside the model's folder")


def test_mesh_folders_also_let_the_files_camera_be_read(tmp_path):
    import json

    model_dir, buffers = tmp_path / "model", tmp_path / "buffers"
    model_dir.mkdir()
    buffers.mkdir()
    small_png(model_dir / "pic.png")
    path, blob = _gltf_with_picture(model_dir, "pic.png", "../buffers/b.bin")
    (buffers / "b.bin").write_bytes(blob)
    doc = json.loads(path.read_text())
    doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}]
    doc["nodes"].append({"camera": 0, "translation": [0.5, 0.5, 3]})
    doc["scenes"][0]["nodes"].append(1)
    path.write_text(json.dumps(doc))
    scene = tmp_path / "s.toml"
    scene.write_text('[mesh]\npath = "model/model.gltf"\n[camera]\nfrom_file = 0\n')
    one_line(render(tmp_path, scene), "../buffers/b.bin: outside the model's folder")
    scene.write_text('[mesh]\npath = "model/model.gltf"\nfolders = ["buffers"]\n[camera]\nfrom_file = 0\n')
    r = render(tmp_path, scene)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
