"""A glTF file's own lights (KHR_lights_punctual) and the exposure and tone map their physical units call for:
each light type placed by a turned and moved node, against the float64 reference; the range window, glTF's
cone falloff, the exposure and Khronos PBR Neutral against their formulas typed here; a scene file's lights
over the file's; the note that says which. Every file is written by the test."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from checks import compare_with_reference
from gltf_files import Gltf
from reference import camera_rays
from shadeview import (AmbientLight, Camera, DirectionalLight, Material, MeshError, PointLight, RenderSettings, Scene,
                       SceneError, SpotLight, make_primitive)
from shadeview.gpu.variants import key_for
from shadeview.io.loaders import file_lights

EXT = "KHR_lights_punctual"


def _turn(axis, degrees):
    """The unit quaternion (x, y, z, w) of a turn by ``degrees`` about ``axis``."""
    h = math.radians(degrees) / 2
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    return [*(a * math.sin(h)), math.cos(h)]


def _rotation(axis, degrees):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    x, y, z = a
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + s * k + (1 - c) * k @ k


def _lit_file(path, geometry, lights, placements):
    """A glTF of ``geometry`` (a Mesh) and the KHR_lights_punctual ``lights``, each placed by a child node
    (``placements``: (light index, parent fields, child fields)) under a parent node of its own."""
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(geometry.positions, geometry.faces, NORMAL=geometry.vertex_normals)))
    g.doc["extensions"] = {EXT: {"lights": lights}}
    g.doc["extensionsUsed"] = [EXT]
    for index, parent, child in placements:
        c = g.node(root=False, extensions={EXT: {"light": index}}, **child)
        g.node(children=[c], **parent)
    return g.write_glb(path)


SPHERE = make_primitive("icosphere", subdivisions=4, normals="exact")
# The parent turns 40° about (1, 1, 0) and moves by (0.3, -0.2, 0.1); the child moves by (0, 0, 2.6) in its
# frame and turns 20° about +X: a light at parent · child, looking down their −Z.
PARENT = {"translation": [0.3, -0.2, 0.1], "rotation": _turn((1, 1, 0), 40), "scale": [1.5, 1.5, 1.5]}
CHILD = {"translation": [0.0, 0.0, 1.8], "rotation": _turn((1, 0, 0), 20)}


def _placed():
    """The light's world position and its −Z, by hand: T_p R_p S_p (T_c R_c)."""
    rp, rc = _rotation((1, 1, 0), 40), _rotation((1, 0, 0), 20)
    position = np.array([0.3, -0.2, 0.1]) + rp @ (1.5 * np.array([0.0, 0.0, 1.8]))
    forward = rp @ rc @ np.array([0.0, 0.0, -1.0])  # the parent's uniform scale changes no direction
    return position, forward


LIGHTS = {
    "directional": {"type": "directional", "color": [1.0, 0.9, 0.8], "intensity": 0.9},
    "point": {"type": "point", "color": [0.8, 0.9, 1.0], "intensity": 7.0},
    "spot": {"type": "spot", "color": [1.0, 1.0, 0.9], "intensity": 9.0,
             "spot": {"innerConeAngle": 0.12, "outerConeAngle": 0.42}},
}


def test_each_light_is_placed_by_its_nodes_world_matrix_in_the_extensions_units(tmp_path):
    path = _lit_file(tmp_path / "l.glb", SPHERE, list(LIGHTS.values()),
                     [(i, PARENT, CHILD) for i in range(len(LIGHTS))])
    directional, point, spot = file_lights(path)
    position, forward = _placed()
    assert isinstance(directional, DirectionalLight) and isinstance(point, PointLight) and isinstance(spot, SpotLight)
    np.testing.assert_allclose(directional.direction, forward, atol=1e-12)
    np.testing.assert_allclose(directional.intensity, (0.9, 0.81, 0.72), atol=1e-12)  # lux × colour
    np.testing.assert_allclose(point.position, position, atol=1e-12)
    np.testing.assert_allclose(point.intensity, (5.6, 6.3, 7.0), atol=1e-12)  # candela × colour
    assert point.attenuation == (0.0, 0.0, 1.0) and point.range is None  # glTF's inverse square, no window
    np.testing.assert_allclose(spot.position, position, atol=1e-12)
    np.testing.assert_allclose(spot.direction, forward, atol=1e-12)
    assert (spot.cutoff, spot.inner) == (pytest.approx(math.degrees(0.42)), pytest.approx(math.degrees(0.12)))
    assert spot.falloff == "gltf" and spot.attenuation == (0.0, 0.0, 1.0)


def _default_spot_cone(tmp_path):
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(SPHERE.positions, SPHERE.faces)))
    g.doc["extensions"] = {EXT: {"lights": [{"type": "spot", "spot": {}}]}}
    g.node(extensions={EXT: {"light": 0}})
    (spot,) = file_lights(g.write_gltf(tmp_path / "d.gltf"))
    return spot


def test_a_spots_cone_defaults_to_the_extensions_0_and_a_quarter_turn(tmp_path):
    spot = _default_spot_cone(tmp_path)
    assert (spot.inner, spot.cutoff) == (0.0, pytest.approx(45.0)) and spot.intensity == (1.0, 1.0, 1.0)
    assert spot.direction == (0.0, 0.0, -1.0) and spot.position == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("kind", list(LIGHTS))
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_a_files_light_renders_as_the_reference_says(renderer, tmp_path, kind, shading):
    # A point or spot 2.7 from the centre with range 3.2: the window takes 8 % to 90 % of the light across the sphere.
    light = LIGHTS[kind] if kind == "directional" else {**LIGHTS[kind], "range": 3.2}
    path = _lit_file(tmp_path / "l.glb", SPHERE, [light], [(0, PARENT, CHILD)])
    scene = Scene.from_mesh(path)
    assert [light.type for light in scene.lights] == ["ambient", kind]
    # Material kept below the clamp where the light is brightest, so the comparison sees every pixel's value.
    scene = scene.replace(objects=tuple(dataclasses.replace(o, material=Material(kd=(0.5, 0.45, 0.4), ks=(0.1,) * 3,
                                                                                 shininess=20.0))
                                        for o in scene.objects),
                          render=dataclasses.replace(scene.render, width=96, height=96, exposure=0.5))
    # Measured worst over the nine (EGL llvmpipe): p99 0.00017/255 (spot, Phong), RMSE 0.000041/255.
    compare_with_reference(renderer, scene, shading, min_covered=2000, p99=0.0004 / 255, rmse=0.0001 / 255)


# A square of side 2 in z = 0 facing +z, seen straight down from z = 3: every pixel's point is known in closed form.
PLANE = make_primitive("plane", subdivisions=8, size=2.0, normals="exact")
TOP = Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=45.0)
W = H = 80
MATTE = Material(ka=(1.0, 1.0, 1.0), kd=(0.6, 0.6, 0.6), ks=(0.0, 0.0, 0.0))
IA = 0.05


def _plane_points():
    """Each pixel centre's point on the plane, and whether it lies well inside the square (away from its edges)."""
    eye, dirs, _ = camera_rays(TOP, W, H)
    t = -eye[2] / dirs[..., 2]
    P = eye + t[..., None] * dirs
    return P, (np.abs(P[..., 0]) < 0.97) & (np.abs(P[..., 1]) < 0.97)


def _plane_scene(tmp_path, light, **render):
    """The plane lit by one glTF light at the node ``light[1]`` (and the ambient IA), its material MATTE, linear."""
    path = _lit_file(tmp_path / "p.glb", PLANE, [light[0]], [(0, {}, light[1])])
    scene = Scene.from_mesh(path)
    lights = tuple(AmbientLight((IA,) * 3) if lt.type == "ambient" else lt for lt in scene.lights)
    return scene.replace(objects=tuple(dataclasses.replace(o, material=MATTE) for o in scene.objects), lights=lights,
                         camera=TOP, render=RenderSettings(width=W, height=H, srgb=False, **render))


def _typed_point(P, position, intensity, rng):
    """I = ka Ia + kd Ip f max(N·L, 0) on the plane (N = +z), f = 1/d² windowed by max(min(1 − (d/r)⁴, 1), 0)
    (KHR_lights_punctual's recommended range attenuation)."""
    D = np.asarray(position) - P
    d = np.linalg.norm(D, axis=-1)
    window = np.maximum(np.minimum(1.0 - (d / rng) ** 4, 1.0), 0.0) if rng else 1.0
    ndotl = np.maximum(D[..., 2] / d, 0.0)
    return IA + 0.6 * intensity * window / d**2 * ndotl, d


def test_the_range_window_follows_the_extensions_formula_and_is_dark_beyond_it(renderer, tmp_path):
    light = ({"type": "point", "intensity": 1.2, "range": 1.5}, {"translation": [0.25, -0.15, 0.9]})
    scene = _plane_scene(tmp_path, light)
    key = key_for(scene, "phong")
    assert key.att_range and "ATT_RANGE" in key.defines()
    got = renderer.render(scene, "phong")[..., 0]
    P, inside = _plane_points()
    want, d = _typed_point(P, (0.25, -0.15, 0.9), 1.2, 1.5)
    err = np.abs(got - want)[inside]
    assert err.max() < 1e-6, err.max()  # measured 3.6e-7 (EGL llvmpipe)
    beyond = inside & (d > 1.5)
    assert beyond.sum() > 300 and np.all(got[beyond] == pytest.approx(IA, abs=1e-6))  # only the ambient
    unwindowed = renderer.render(scene.replace(lights=tuple(dataclasses.replace(lt, range=None) if lt.type == "point"
                                                            else lt for lt in scene.lights)), "phong")[..., 0]
    assert (unwindowed[beyond] - IA).min() > 0.05  # the window, not the falloff, darkens them


def test_gltfs_spot_falloff_is_t_squared_between_its_cones(renderer, tmp_path):
    # At (1.2, 0, 1.2), turned 45° about +Y: its −Z points at the origin.
    inner, outer = 0.15, 0.45
    light = ({"type": "spot", "intensity": 2.5, "spot": {"innerConeAngle": inner, "outerConeAngle": outer}},
             {"translation": [1.2, 0.0, 1.2], "rotation": _turn((0, 1, 0), 45)})
    scene = _plane_scene(tmp_path, light)
    got = renderer.render(scene, "phong")[..., 0]
    P, inside = _plane_points()
    D = np.array([1.2, 0.0, 1.2]) - P
    d = np.linalg.norm(D, axis=-1)
    L = D / d[..., None]
    cos_g = -(L @ np.array([-math.sqrt(0.5), 0.0, -math.sqrt(0.5)]))
    t = np.clip((cos_g - math.cos(outer)) / (math.cos(inner) - math.cos(outer)), 0.0, 1.0)
    want = IA + 0.6 * 2.5 * t * t / d**2 * np.maximum(L[..., 2], 0.0)
    edge = inside & (t > 0) & (t < 1)
    assert edge.sum() > 300, "the falloff band must cross the picture"
    err = np.abs(got - want)[inside]
    assert err.max() < 3e-6, err.max()  # measured 1.2e-6 (EGL llvmpipe)
    # The classic smoothstep over the same cones is another picture: the choice is the spot's.
    smooth = renderer.render(scene.replace(lights=tuple(dataclasses.replace(lt, falloff="smoothstep")
                                                        if lt.type == "spot" else lt for lt in scene.lights)),
                             "phong")[..., 0]
    assert np.abs(smooth - got)[edge].max() > 0.05


def _neutral(c):
    """Khronos PBR Neutral as its specification writes it (KhronosGroup/ToneMapping, PBR_Neutral/README.md)."""
    f90, ks, kd = 0.04, 0.8 - 0.04, 0.15
    out = np.empty_like(c)
    for i, rgb in enumerate(c.reshape(-1, 3)):
        x = rgb.min()
        f = x - x * x / (4 * f90) if x <= 2 * f90 else f90
        p = (rgb - f).max()
        pn = 1 - (1 - ks) ** 2 / (p + 1 - 2 * ks)
        g = 1 / (kd * (p - pn) + 1)
        out.reshape(-1, 3)[i] = rgb - f if p <= ks else (rgb - f) * pn / p * g + pn * (1 - g)
    return out


POINT_ABOVE = ({"type": "point", "color": [1.0, 0.7, 0.4], "intensity": 3.0}, {"translation": [0.1, 0.2, 0.8]})


def _typed_colour(P):
    D = np.array([0.1, 0.2, 0.8]) - P
    d = np.linalg.norm(D, axis=-1)
    return IA + 0.6 * 3.0 * np.array([1.0, 0.7, 0.4]) / (d**2)[..., None] * np.maximum(D[..., 2] / d, 0.0)[..., None]


def test_exposure_scales_before_the_clamp(renderer, tmp_path):
    scene = _plane_scene(tmp_path, POINT_ABOVE, exposure=0.4)
    assert "EXPOSURE" in key_for(scene, "phong").defines()
    P, inside = _plane_points()
    linear = _typed_colour(P)
    assert linear[inside].max() > 1.5  # unexposed, the light's foot would clip
    got = renderer.render(scene, "phong")
    err = np.abs(got - np.clip(0.4 * linear, 0, 1))[inside]
    assert err.max() < 1e-6, err.max()  # measured 4.0e-7 (EGL llvmpipe)
    # Unclamped output (the terms' linear values, HDR arrays) takes no exposure: it is the model's value.
    hdr = renderer.render(scene, "phong", clamp=False)
    assert np.array_equal(hdr, renderer.render(scene.replace(render=dataclasses.replace(scene.render, exposure=1.0)),
                                               "phong", clamp=False))
    assert np.abs(hdr - linear)[inside].max() < 2e-6


def test_khronos_pbr_neutral_follows_its_specification(renderer, tmp_path):
    scene = _plane_scene(tmp_path, POINT_ABOVE, exposure=1.3, tone_map="khronos_neutral")
    assert key_for(scene, "phong").defines()["TONE_MAP"] == 1
    P, inside = _plane_points()
    want = _neutral(1.3 * _typed_colour(P))
    got = renderer.render(scene, "phong")
    assert (1.3 * _typed_colour(P))[inside].max() > 2.0 and want[inside].max() <= 1.0  # compressed, not clipped
    err = np.abs(got - want)[inside]
    assert err.max() < 1e-6, err.max()  # measured 3.7e-7 (EGL llvmpipe)


def test_the_defaults_compile_none_of_it(tmp_path):
    scene = Scene.from_mesh(SPHERE)
    d = key_for(scene, "phong").defines()
    assert not {"ATT_RANGE", "SPOT_GLTF", "EXPOSURE", "TONE_MAP"} & set(d)
    assert scene.render.exposure == 1.0 and scene.render.tone_map == "none" and scene.lights_note is None


def _scene_file(tmp_path, lights_toml=""):
    _lit_file(tmp_path / "l.glb", SPHERE, list(LIGHTS.values()), [(i, PARENT, CHILD) for i in range(len(LIGHTS))])
    (tmp_path / "s.toml").write_text('[mesh]\npath = "l.glb"\ntransform = [[1, 0, 0, 2], [0, 1, 0, 0], [0, 0, 1, 0], '
                                     '[0, 0, 0, 1]]\n[render]\nwidth = 64\nheight = 48\n' + lights_toml)
    return tmp_path / "s.toml"


def test_a_scene_file_takes_the_mesh_files_lights_moved_by_its_transform(tmp_path):
    scene = Scene.load(_scene_file(tmp_path))
    position, forward = _placed()
    assert [lt.type for lt in scene.lights] == ["ambient", "directional", "point", "spot"]
    np.testing.assert_allclose(scene.lights[2].position, position + (2.0, 0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(scene.lights[3].direction, forward, atol=1e-12)
    assert scene.lights_note == "the file's 3 (KHR_lights_punctual), with the default ambient"


def test_a_scene_files_lights_win_over_the_files_and_say_so(tmp_path):
    scene = Scene.load(_scene_file(tmp_path, '[[lights]]\ntype = "directional"\ndirection = [0, -1, 0]\n'
                                             "intensity = [1, 1, 1]\n"))
    assert scene.lights == (DirectionalLight(direction=(0.0, -1.0, 0.0), intensity=(1.0, 1.0, 1.0)),)
    assert scene.lights_note.startswith("the scene file's 1 (the mesh file's 3 KHR_lights_punctual lights")


def test_the_command_line_says_whose_lights_the_picture_has(tmp_path):
    path = _lit_file(tmp_path / "l.glb", SPHERE, list(LIGHTS.values()), [(i, PARENT, CHILD) for i in range(3)])
    run = lambda *a: subprocess.run([sys.executable, "-m", "shadeview", "render", *a, "-o", "o.png", "--size",
                                     "32x32"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    r = run(str(path), "--exposure", "0.25", "--tone-map", "khronos_neutral")
    assert r.returncode == 0, r.stderr
    assert "shadeview: note: lights: the file's 3 (KHR_lights_punctual), with the default ambient" in r.stderr
    assert "warning" not in r.stderr  # the extension is read now, not ignored
    r = run(str(_scene_file(tmp_path, '[[lights]]\ntype = "ambient"\nintensity = [1, 1, 1]\n')))
    assert r.returncode == 0 and "note: lights: the scene file's 1" in r.stderr, r.stderr
    r = run(str(path), "--exposure", "0")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--exposure" in r.stderr


def test_scene_files_check_the_new_keys(tmp_path):
    (tmp_path / "s.toml").write_text('[mesh]\nprimitive = "cube"\n[render]\ntone_map = "aces"\n')
    with pytest.raises(SceneError, match="render.tone_map"):
        Scene.load(tmp_path / "s.toml")
    (tmp_path / "s.toml").write_text('[mesh]\nprimitive = "cube"\n[render]\nexposure = 0\n')
    with pytest.raises(SceneError, match="render.exposure"):
        Scene.load(tmp_path / "s.toml")
    (tmp_path / "s.toml").write_text('[mesh]\nprimitive = "cube"\n[[lights]]\ntype = "spot"\nposition = [0, 2, 0]\n'
                                     'direction = [0, -1, 0]\nintensity = [1, 1, 1]\ncutoff = 30\nfalloff = "gltf"\n'
                                     "range = 5\n")
    (spot,) = Scene.load(tmp_path / "s.toml").lights
    assert (spot.falloff, spot.range) == ("gltf", 5.0)
    with pytest.raises(SceneError, match="range"):
        Scene.from_mesh(SPHERE, lights=[PointLight(range=-1.0)])


@pytest.mark.parametrize("light, message", [
    ({"type": "area"}, "type is 'area'"),
    ({"type": "spot"}, "without its spot object"),
    ({"type": "spot", "spot": {"innerConeAngle": 0.5, "outerConeAngle": 0.5}}, "innerConeAngle"),
    ({"type": "point", "range": 0}, "range must be > 0"),
    ({"type": "point", "intensity": -1}, "intensity and color"),
])
def test_a_bad_light_is_one_line(tmp_path, light, message):
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(SPHERE.positions, SPHERE.faces)))
    g.doc["extensions"] = {EXT: {"lights": [light]}}
    g.node(extensions={EXT: {"light": 0}})
    with pytest.raises(MeshError, match=message):
        file_lights(g.write_gltf(tmp_path / "b.gltf"))
    g.doc["nodes"][1]["extensions"][EXT]["light"] = 3
    with pytest.raises(MeshError, match="names light 3"):
        file_lights(g.write_gltf(tmp_path / "b.gltf"))


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_explain_knows_the_files_lights_the_exposure_and_the_tone_map(renderer, tmp_path, shading):
    from shadeview.lesson.explain import explain

    path = _lit_file(tmp_path / "l.glb", SPHERE, [{**LIGHTS["spot"], "range": 4.0}, LIGHTS["point"]],
                     [(0, PARENT, CHILD), (1, {}, {"translation": [1.2, 0.8, 1.6]})])
    scene = Scene.from_mesh(path)
    scene = scene.replace(render=dataclasses.replace(scene.render, width=64, height=64, exposure=1.7,
                                                     tone_map="khronos_neutral"))
    frame = renderer.render_frame(scene, shading, face=True)
    ys, xs = np.nonzero(frame.face >= 0)
    worst, compressed = 0.0, 0
    for k in np.random.default_rng(3).choice(len(xs), 60, replace=False):
        x, y = int(xs[k]), int(ys[k])
        e = explain(scene, renderer.surface_at(scene, x, y, shading), shading)
        worst = max(worst, float(np.abs(e.shown.output - frame.color[y, x]).max()))
        compressed += float(np.max(e.shown.unclamped)) * 1.7 > 0.8  # where the tone map bends the curve
    assert compressed > 5
    assert worst < 3e-6, worst  # measured 1.4e-6 (EGL llvmpipe)


def test_the_viewers_status_line_says_whose_lights(tmp_path):
    from shadeview.viewer.state import ViewerState

    path = _lit_file(tmp_path / "l.glb", SPHERE, list(LIGHTS.values()), [(i, PARENT, CHILD) for i in range(3)])
    status = ViewerState.for_scene(Scene.from_mesh(path)).status()
    assert "lights: the file's 3 (KHR_lights_punctual)" in status and "world lights" in status
    assert "lights: the file's" not in ViewerState.for_scene(Scene.from_mesh(SPHERE)).status()


@pytest.mark.parametrize("command", ["view", "serve", "render", "explain"])
def test_every_front_end_of_a_file_takes_the_exposure_the_tone_map_and_the_model(command, tmp_path):
    """A glTF file's lights are in lux and candela: view and serve take --exposure and --tone-map as render and
    explain do, and --illumination, each reaching the scene they open."""
    from shadeview.cli import build_parser
    from shadeview.cli.inputs import load_input

    extra = {"render": ["-o", str(tmp_path / "x.png")], "explain": ["--pixel", "1,1"]}.get(command, [])
    mesh = str(Path(__file__).resolve().parents[1] / "meshes" / "icosphere-3.obj")
    args = build_parser().parse_args([command, mesh, "--exposure", "0.25", "--tone-map", "khronos_neutral",
                                      "--illumination", "blinn", *extra])
    scene = load_input(args)
    assert scene.render.exposure == 0.25 and scene.render.tone_map == "khronos_neutral"
    assert {scene.material_of(o).illumination for o in scene.objects} == {"blinn"}
