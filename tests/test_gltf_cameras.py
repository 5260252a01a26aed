"""Cameras from the file: glTF's perspective and orthographic cameras on nodes, by camera.from_file in a scene
file and --camera on the command line; each refusal is one line."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

from checks import compare_with_reference
from gltf_files import SQUARE_UV, Gltf, square_file
from shadeview import Camera, MeshError, Scene, SceneError, make_primitive
from shadeview.io.loaders import file_cameras

YFOV = 0.7


def _sphere_file(path, *camera_nodes, kind="perspective"):
    """An icosphere's glTF with cameras on the given nodes (dicts of translation/rotation)."""
    s = make_primitive("icosphere", subdivisions=3, normals="exact")
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(s.positions, s.faces, NORMAL=s.vertex_normals)))
    cam = {"type": kind, kind: {"yfov": YFOV, "znear": 0.1, "zfar": 50.0} if kind == "perspective" else
           {"xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 50.0}}
    g.doc["cameras"] = [cam]
    for fields in camera_nodes:
        g.node(camera=0, **fields)
    return g.write_glb(path)


def _quaternion_about_y(degrees):
    h = math.radians(degrees) / 2
    return [0.0, math.sin(h), 0.0, math.cos(h)]


def test_a_node_places_its_camera(tmp_path):
    path = _sphere_file(tmp_path / "c.glb", {"translation": [0.0, 0.0, 3.0]},
                        {"translation": [3.0, 0.5, 0.0], "rotation": _quaternion_about_y(90)})
    (e0, t0, u0, fov, near, far, half), (e1, t1, u1, *_rest) = file_cameras(path)
    np.testing.assert_allclose(e0, (0, 0, 3))
    np.testing.assert_allclose(t0, (0, 0, 2))
    np.testing.assert_allclose(u0, (0, 1, 0), atol=1e-12)
    assert (fov, near, far, half) == (pytest.approx(math.degrees(YFOV)), 0.1, 50.0, None)
    # Turned 90 degrees about +Y, the camera's -Z looks down world -X.
    np.testing.assert_allclose(np.subtract(t1, e1), (-1, 0, 0), atol=1e-12)


def test_a_scene_file_renders_from_the_files_camera(renderer, tmp_path):
    _sphere_file(tmp_path / "c.glb", {"translation": [0.4, 0.6, 3.2]})
    (tmp_path / "s.toml").write_text('[mesh]\npath = "c.glb"\n[camera]\nfrom_file = 0\n'
                                     "[render]\nwidth = 96\nheight = 80\n")
    scene = Scene.load(tmp_path / "s.toml")
    assert scene.camera == Camera(eye=(0.4, 0.6, 3.2), target=(0.4, 0.6, 2.2), up=(0.0, 1.0, 0.0),
                                  fov=pytest.approx(math.degrees(YFOV)), near=0.1, far=50.0)
    by_hand = scene.replace(camera=Camera(eye=(0.4, 0.6, 3.2), target=(0.4, 0.6, 0.0), fov=math.degrees(YFOV),
                                          near=0.1, far=50.0))
    np.testing.assert_allclose(renderer.render(scene, "phong"), renderer.render(by_hand, "phong"), atol=1e-6)
    compare_with_reference(renderer, scene, "phong", min_covered=1500)


def test_the_refusals_are_one_line(tmp_path):
    _sphere_file(tmp_path / "c.glb", {"translation": [0.0, 0.0, 3.0]})
    for body, match in (('[camera]\nfrom_file = 1\n', r"camera\.from_file: camera 1: .* holds 1 \(0 to 0\)"),
                        ('[camera]\nfrom_file = 0\neye = [0, 0, 5]\n', "give no other camera key")):
        (tmp_path / "s.toml").write_text('[mesh]\npath = "c.glb"\n' + body)
        with pytest.raises(SceneError, match=match):
            Scene.load(tmp_path / "s.toml")
    (tmp_path / "p.toml").write_text('[mesh]\nprimitive = "icosphere"\n[camera]\nfrom_file = 0\n')
    with pytest.raises(SceneError, match="the scene has no mesh file"):
        Scene.load(tmp_path / "p.toml")
    bad = _square_with_cameras(ymag=0.0)
    with pytest.raises(MeshError, match=r"cameras\[1\] has xmag 1.0, ymag 0.0.*not a usable orthographic view"):
        file_cameras(bad.write_glb(tmp_path / "o.glb"))


def test_the_command_line_takes_a_camera(tmp_path):
    path = _sphere_file(tmp_path / "c.glb", {"translation": [0.0, 0.0, 3.0]})
    run = lambda *a: subprocess.run([sys.executable, "-m", "shadeview", "render", str(path), *a], cwd=tmp_path,
                                    capture_output=True, text=True, timeout=120)
    ok = run("--camera", "0", "--size", "64x48", "-o", "a.png")
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "a.png").exists()
    bad = run("--camera", "3", "-o", "b.png")
    assert bad.returncode != 0 and "Traceback" not in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    assert "camera 3" in bad.stderr and not (tmp_path / "b.png").exists()


def _square_with_cameras(ymag=1.0, xmag=1.0, znear=0.0, ignored=()):
    """The unit square (0..1 in x and y, z = 0) with a texture, a perspective camera (0) and an orthographic
    one (1), both on nodes at (0.5, 0.5, 3) looking down -Z, and the ``ignored`` extensions."""
    g = square_file(TEXCOORD_0=SQUARE_UV)
    g.doc["meshes"][0]["primitives"][0]["material"] = 0
    g.material(pbrMetallicRoughness={"baseColorTexture": {"index": g.picture((200, 40, 40))}})
    g.doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": YFOV, "znear": 0.1}},
                        {"type": "orthographic", "orthographic": {"xmag": xmag, "ymag": ymag, "znear": znear,
                                                                   "zfar": 10.0}}]
    g.node(camera=0, translation=[0.5, 0.5, 3.0])
    g.node(camera=1, translation=[0.5, 0.5, 3.0])
    g.doc["extensionsUsed"] = list(ignored)
    return g


@pytest.mark.parametrize("size, ymag", [((64, 64), 1.0), ((96, 64), 1.0), ((80, 40), 0.5)])
def test_an_orthographic_file_camera_draws_the_square_at_its_analytic_size(renderer, tmp_path, size, ymag):
    _square_with_cameras(ymag=ymag).write_glb(tmp_path / "o.glb")
    (tmp_path / "s.toml").write_text(f'[mesh]\npath = "o.glb"\n[camera]\nfrom_file = 1\n'
                                     f"[render]\nwidth = {size[0]}\nheight = {size[1]}\n")
    scene = Scene.load(tmp_path / "s.toml")
    assert scene.camera.ortho_half_height == ymag and scene.camera.near == pytest.approx(1e-6)
    mask = renderer.render_frame(scene, "phong", mask=True).mask
    w, h = size
    # The view is 2·ymag tall and (w/h)·2·ymag wide, centred on the square: the square's side is h/(2·ymag)
    # pixels on both axes (the frame's aspect sets the width, as it does for a perspective camera).
    side = h / (2 * ymag)
    rows, cols = np.nonzero(mask)
    assert (rows.min(), rows.max() + 1) == (round(h / 2 - side / 2), round(h / 2 + side / 2))
    assert (cols.min(), cols.max() + 1) == (round(w / 2 - side / 2), round(w / 2 + side / 2))
    assert mask.sum() == round(side) ** 2
    # The same camera at twice the distance draws the square the same size: no perspective.
    far = scene.replace(camera=dataclasses.replace(scene.camera, eye=(0.5, 0.5, 6.0), target=(0.5, 0.5, 5.0)))
    np.testing.assert_array_equal(renderer.render_frame(far, "phong", mask=True).mask, mask)


def test_a_scene_files_own_camera_can_be_orthographic(renderer, tmp_path):
    _square_with_cameras().write_glb(tmp_path / "o.glb")
    (tmp_path / "s.toml").write_text('[mesh]\npath = "o.glb"\n[camera]\neye = [0.5, 0.5, 4]\ntarget = [0.5, 0.5, 0]\n'
                                     "ortho_half_height = 0.5\n[render]\nwidth = 40\nheight = 40\n")
    scene = Scene.load(tmp_path / "s.toml")
    assert scene.camera.ortho_half_height == 0.5
    assert renderer.render_frame(scene, "phong", mask=True).mask.all()  # the unit square fills a view 1 tall


def test_the_command_line_takes_either_camera_of_a_mixed_file_and_warns_once(tmp_path):
    path = _square_with_cameras(ignored=["KHR_materials_iridescence"]).write_glb(tmp_path / "m.glb")
    run = lambda *a: subprocess.run([sys.executable, "-m", "shadeview", "render", str(path), *a], cwd=tmp_path,
                                    capture_output=True, text=True, timeout=120)
    for index in ("0", "1"):
        done = run("--camera", index, "--size", "64x64", "-o", f"c{index}.png")
        assert done.returncode == 0, done.stderr
        lines = done.stderr.strip().splitlines()
        # Read twice (its parts, then its cameras), with a picture read between: the warning is given once.
        assert len(lines) == 1 and "KHR_materials_iridescence" in lines[0], done.stderr
    from PIL import Image

    perspective, ortho = (np.asarray(Image.open(tmp_path / f"c{i}.png").convert("L")) > 0 for i in "01")
    assert ortho.sum() == 32 * 32  # ymag 1: the unit square is half the frame's height
    side = 64 / (2 * 3.0 * math.tan(YFOV / 2))  # the perspective camera, 3 units away
    assert abs(perspective.sum() - side ** 2) < 4 * side
