"""The illumination model, the second axis beside the shading model: Blinn–Phong and glTF's BRDF (``pbr``)
in each of flat, Gouraud and Phong shading, against the float64 reference (tests/reference.py) under each
light type; ``pbr``'s directional term against the specification's formulas typed here; the albedo table
(shadeview/core/brdf_albedo.py) against its own integration; a metal under the ambient light alone.

Bounds are about twice the largest error measured (llvmpipe, 96 × 96, every case below, the covered pixels
that show the ray cast's facet): Blinn–Phong RMSE 0.00009/255, p99 0.0002/255; ``pbr`` RMSE 0.00058/255,
p99 0.0029/255 (a metal under several lights, Gouraud), most cases under 0.0005/255 p99.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from checks import compare_with_reference, render_checked
from reference import _raycast, camera_rays
from scenes import sphere_scene

BOUNDS = {"blinn": (0.0004 / 255, 0.0002 / 255), "pbr": (0.006 / 255, 0.0012 / 255)}  # p99, RMSE
PBR = dict(illumination="pbr", metallic=0.3, roughness=0.45, base_color=(0.9, 0.6, 0.35))
MATERIALS = {
    "blinn": dict(illumination="blinn"),
    "pbr": PBR,
    "pbr_metal": dict(PBR, metallic=1.0, roughness=0.3),
    "pbr_dielectric": dict(PBR, metallic=0.0, roughness=0.7, ior=1.8),
}
LIGHTS = ["ambient", "directional", "point", "spot_smooth", "mixed"]
SHADINGS = ["flat", "gouraud", "phong"]


# Blinn–Phong's ambient term is Phong's, so blinn under the ambient light alone is not a case of its own.
CASES = [(lights, material) for lights in LIGHTS for material in sorted(MATERIALS)
         if not (material == "blinn" and lights == "ambient")]


@pytest.mark.parametrize("lights,material", CASES)
@pytest.mark.parametrize("shading", SHADINGS)
def test_matches_the_float64_reference(renderer, shading, lights, material):
    scene = sphere_scene(lights, **MATERIALS[material])
    p99, rmse = BOUNDS[material.split("_")[0]]
    stats, frame, ref = compare_with_reference(renderer, scene, shading, p99=p99, rmse=rmse, min_covered=3000)
    assert 0.02 < float(ref[frame.mask].mean()) < 0.98


@pytest.mark.parametrize("shading", SHADINGS)
def test_each_model_is_its_own_picture(renderer, shading):
    """The three models differ where a highlight is (not a silent fall-back to Phong), and ``phong`` named
    is the default, byte for byte."""
    pics = {m: renderer.render(sphere_scene("mixed", illumination=m), shading) for m in ("phong", "blinn", "pbr")}
    np.testing.assert_array_equal(pics["phong"], renderer.render(sphere_scene("mixed"), shading))
    assert np.abs(pics["blinn"] - pics["phong"]).max() > 0.02
    assert np.abs(pics["pbr"] - pics["phong"]).max() > 0.05


def _coloured(scene):
    """The sphere with vertex colours, so the surface colour C (which multiplies base_color) varies."""
    mesh = scene.mesh
    colors = 0.25 + 0.75 * (mesh.positions - mesh.positions.min(0)) / np.ptp(mesh.positions, axis=0)
    coloured = type(mesh).from_arrays(mesh.positions, mesh.faces, normals="exact", file_normals=mesh.vertex_normals,
                                      colors=colors)
    return scene.replace(mesh=coloured)


@pytest.mark.parametrize("metallic", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("shading", SHADINGS)
def test_a_surface_colour_multiplies_the_base_colour(renderer, shading, metallic):
    """f0 and c_diff vary with C: flat and Gouraud hand on three sums, which each pixel combines exactly."""
    scene = _coloured(sphere_scene("mixed", **dict(PBR, metallic=metallic)))
    compare_with_reference(renderer, scene, shading, p99=BOUNDS["pbr"][0], rmse=BOUNDS["pbr"][1], min_covered=3000)


# --- glTF 2.0, Appendix B, typed from its text (not from tests/reference.py's code) ---

def _spec_brdf_times_pi_nl(N, L, V, base, metallic, roughness, ior=1.5):
    """π·f(L, V)·(N·L), f = (1 − F)·c_diff/π + F·D·Vis, as Appendix B writes each factor."""
    N, L, V = (np.asarray(x, float) / np.linalg.norm(x) for x in (N, L, V))
    H = (L + V) / np.linalg.norm(L + V)
    alpha = max(roughness * roughness, 1e-3)
    heaviside = lambda x: 1.0 if x > 0 else 0.0  # noqa: E731
    NdotH, NdotL, NdotV, HdotL, HdotV, VdotH = N @ H, N @ L, N @ V, H @ L, H @ V, V @ H
    D = alpha**2 * heaviside(NdotH) / (math.pi * (NdotH**2 * (alpha**2 - 1) + 1) ** 2)
    Vis = (heaviside(HdotL) / (abs(NdotL) + math.sqrt(alpha**2 + (1 - alpha**2) * NdotL**2))
           * heaviside(HdotV) / (abs(NdotV) + math.sqrt(alpha**2 + (1 - alpha**2) * NdotV**2)))
    base = np.asarray(base, float)
    c_diff = base + (np.zeros(3) - base) * metallic  # lerp(base, black, metallic)
    dielectric = ((ior - 1) / (ior + 1)) ** 2
    f0 = dielectric + (base - dielectric) * metallic  # lerp(0.04, base, metallic) at ior 1.5
    F = f0 + (1 - f0) * (1 - abs(VdotH)) ** 5
    f = (1 - F) * (1 / math.pi) * c_diff + F * D * Vis
    return math.pi * f * max(NdotL, 0.0)


@pytest.mark.parametrize("case", range(4))
def test_pbr_directional_term_is_the_specifications(renderer, case):
    """One big facet, flat-shaded: its whole colour is the formula at its centroid with its normal, the
    eye's direction from there, one directional light; unclamped, against the formula typed above."""
    from shadeview import Camera, DirectionalLight, Material, Mesh, RenderSettings, Scene

    tilt = [(0.0, 0.0, 1.0), (0.3, 0.2, 1.0), (-0.4, 0.1, 1.0), (0.1, -0.5, 1.0)][case]
    light = [(-0.3, -0.2, -1.0), (0.5, -0.4, -0.8), (-0.5, 0.1, -0.9), (0.2, 0.6, -0.7)][case]
    mat = [(0.2, 0.6, 0.9), (0.0, 0.25, 0.8), (1.0, 0.5, 0.7), (0.5, 0.9, 0.5)][case]  # metallic, roughness, base
    n = np.asarray(tilt) / np.linalg.norm(tilt)
    u = np.cross(n, [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(n, u)
    corners = np.array([-2 * u - 2 * w, 2 * u - 2 * w, 2 * w]) * 1.0  # counter-clockwise about n
    mesh = Mesh.from_arrays(corners, [[0, 1, 2]], normals="angle")
    centroid = corners.mean(axis=0)
    eye = centroid + 3.0 * np.array([0.1, 0.15, 1.0])
    Ip = np.array([1.3, 1.0, 0.8])
    material = Material(illumination="pbr", metallic=mat[0], roughness=mat[1], base_color=(mat[2], 0.4, 0.2))
    scene = Scene(mesh=mesh, material=material, lights=(DirectionalLight(light, tuple(Ip)),),
                  camera=Camera(eye=tuple(eye), target=tuple(centroid), up=(0, 1, 0), fov=30),
                  render=RenderSettings(width=33, height=33))
    frame = render_checked(renderer, scene, "flat", clamp=False)
    assert frame.mask[16, 16]
    expected = Ip * _spec_brdf_times_pi_nl(n, -np.asarray(light), eye - centroid, (mat[2], 0.4, 0.2), mat[0], mat[1])
    assert expected.max() > 0.03
    np.testing.assert_allclose(frame.color[16, 16], expected, rtol=2e-5, atol=1e-6)


# --- the albedo table, and the ambient term it gives ---

def test_the_table_is_its_integration():
    """The shipped nodes are brdf_albedo's integration (recomputed at a few), its stated error is small, and a
    bilinear read between the nodes is within the interpolation error measured here of the exact integral."""
    from shadeview.core import brdf_albedo as b

    tab = b.table()
    assert tab.shape == (b.SIZE, b.SIZE, 3)
    for i, j in ((3, 5), (16, 16), (30, 2)):
        mu, r = i / (b.SIZE - 1), j / (b.SIZE - 1)
        np.testing.assert_allclose(tab[i, j, :2], b.specular_albedo(mu, float(b.alpha_of(r))), atol=1e-12)
        np.testing.assert_allclose(tab[i, j, 2], b.diffuse_albedo(mu), atol=1e-12)
    with np.load(b.PATH) as data:
        assert float(data["error"]) < 8e-3  # 7.7e-3, in the N·V = 0 row; under 1.6e-3 elsewhere
    # Between nodes: the exact integral vs the bilinear read, measured 6.0e-4 at most at these four (3.3e-3
    # over 40 random points with N·V >= 0.05: the table's interpolation error, which the README states).
    for mu, r in ((0.37, 0.52), (0.81, 0.13), (0.15, 0.9), (0.6, 0.31)):
        exact = np.array([*b.specular_albedo(mu, float(b.alpha_of(r))), b.diffuse_albedo(mu)])
        np.testing.assert_allclose(b.lookup(mu, r), exact, atol=1.2e-3)


def test_a_white_dielectric_of_ior_one_reflects_all_but_its_fresnel_loss():
    """Energy: with f0 = 0 (ior 1) and white base, the albedo is E_d, ≤ 1 and near it; a metal's A + B ≤ 1."""
    from shadeview.core import brdf_albedo as b

    tab = b.table()
    assert (tab[1:, :, 2] > 0.97).all() and (tab[..., 2] <= 1.0 + 1e-9).all()
    assert (tab[..., 0] + tab[..., 1] <= 1.0 + 1e-3).all()


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_metal_under_the_ambient_light_shows_its_base_colour_times_its_albedo(renderer, shading):
    """m = 1: c_diff = 0, f0 = base, so I = Ia·(base·A(N·V) + B(N·V)), the metal's directional albedo: checked
    per pixel at the normal and point the model evaluates at, from the package's table read (lookup)."""
    from shadeview import AmbientLight
    from shadeview.core import brdf_albedo as b

    base = np.array([0.95, 0.64, 0.54])  # copper
    Ia = np.array([0.9, 0.8, 0.7])
    scene = sphere_scene("ambient", illumination="pbr", metallic=1.0, roughness=0.35, base_color=tuple(base))
    scene = scene.replace(lights=(AmbientLight(tuple(Ia)),))
    frame = render_checked(renderer, scene, shading, face=True)
    mesh = scene.mesh
    eye, dirs, _ = camera_rays(scene.camera, 96, 96)
    face, bary, t = _raycast(mesh.positions, mesh.faces, eye, dirs)
    both = frame.mask & (face >= 0) & (frame.face == face)
    tri = mesh.faces[np.maximum(face, 0)]
    if shading == "flat":
        P = mesh.positions[mesh.faces].mean(axis=1)[np.maximum(face, 0)]
        N = mesh.face_normals[np.maximum(face, 0)]
        nv = np.sum(N * (eye - P), axis=-1) / np.linalg.norm(eye - P, axis=-1)
        A, B, _ = np.moveaxis(b.lookup(nv, 0.35), -1, 0)
    elif shading == "gouraud":  # the albedo at the vertices, interpolated
        vnv = np.sum(mesh.vertex_normals * (eye - mesh.positions), axis=-1) / np.linalg.norm(eye - mesh.positions,
                                                                                                axis=-1)
        at_v = b.lookup(vnv, 0.35)
        A, B, _ = np.moveaxis(np.einsum("hwk,hwkc->hwc", bary, at_v[tri]), -1, 0)
    else:
        P = np.einsum("hwk,hwkc->hwc", bary, mesh.positions[tri])
        N = np.einsum("hwk,hwkc->hwc", bary, mesh.vertex_normals[tri])
        N /= np.maximum(np.linalg.norm(N, axis=-1, keepdims=True), 1e-300)  # misses' zeros stay 0
        nv = np.sum(N * (eye - P), axis=-1) / np.linalg.norm(eye - P, axis=-1)
        A, B, _ = np.moveaxis(b.lookup(nv, 0.35), -1, 0)
    expected = Ia * (base * A[..., None] + B[..., None])
    err = np.abs(frame.color - expected)[both]
    assert both.sum() > 3000 and np.percentile(err, 99) < 0.01 / 255, np.percentile(err, 99) * 255
    # the hue is the base colour's: the albedo's B (what F's (1 − f0) part adds) is small beside base·A
    hue = (frame.color / Ia)[both]
    ratio = hue / hue[:, :1]
    facing = (A > 0.5)[both]
    np.testing.assert_allclose(np.median(ratio[facing], axis=0), base / base[0], rtol=0.03)


def test_pbr_ignores_the_classic_coefficients(renderer):
    """ka, kd, ks and shininess change nothing under pbr; base_color, metallic, roughness and ior each do."""
    scene = sphere_scene("mixed", **PBR)
    ref = renderer.render(scene, "phong")
    odd = scene.replace(material=dataclasses.replace(scene.material, ka=(1, 0, 0), kd=(0, 1, 0), ks=(0, 0, 1),
                                                     shininess=3.0))
    np.testing.assert_array_equal(renderer.render(odd, "phong"), ref)
    for change in (dict(base_color=(0.2, 0.9, 0.3)), dict(metallic=0.9), dict(roughness=0.9), dict(ior=2.5)):
        other = scene.replace(material=dataclasses.replace(scene.material, **change))
        assert np.abs(renderer.render(other, "phong") - ref).max() > 0.01, change


# --- scene files, the command line and the viewer ---

_SCENE = """
[mesh]
primitive = "icosphere"
subdivisions = 2
[material]
{material}
[[lights]]
type = "directional"
direction = [-1, -0.7, -1.2]
intensity = 1.0
[render]
width = 48
height = 48
"""


def _scene_file(tmp_path, material: str):
    path = tmp_path / "scene.toml"
    path.write_text(_SCENE.format(material=material))
    return path


def test_a_scene_file_names_each_model_with_its_own_keys(tmp_path):
    from shadeview import Scene
    from shadeview.model.schema import Invalid

    pbr = Scene.load(_scene_file(tmp_path, 'illumination = "pbr"\nbase_color = [0.9, 0.6, 0.3]\nmetallic = 1\n'
                                           'roughness = 0.25\nior = 1.7\nke = [0.1, 0, 0]'))
    m = pbr.material
    assert (m.illumination, m.base_color, m.metallic, m.roughness, m.ior, m.ke) == (
        "pbr", (0.9, 0.6, 0.3), 1.0, 0.25, 1.7, (0.1, 0.0, 0.0))
    blinn = Scene.load(_scene_file(tmp_path, 'illumination = "blinn"\nkd = 0.4\nks = 0.6\nshininess = 50'))
    assert (blinn.material.illumination, blinn.material.kd, blinn.material.shininess) == ("blinn", (0.4,) * 3, 50)
    for bad, key in (('illumination = "pbr"\nkd = 0.5', "kd"), ('illumination = "phong"\nmetallic = 0.5', "metallic"),
                     ('illumination = "blinn"\nroughness = 0.5', "roughness")):
        with pytest.raises((Invalid, Exception), match=f"material.{key}: not read by illumination"):
            Scene.load(_scene_file(tmp_path, bad))
    for bad, what in (('illumination = "cook"', "illumination"), ('illumination = "pbr"\nmetallic = 1.5', "metallic"),
                      ('illumination = "pbr"\nroughness = -0.1', "roughness"), ('illumination = "pbr"\nior = 0.5', "ior")):
        with pytest.raises(Exception, match=f"material.{what}"):
            Scene.load(_scene_file(tmp_path, bad))


def test_the_command_line_overrides_every_materials_model(tmp_path):
    from test_cli import run

    path = _scene_file(tmp_path, 'illumination = "pbr"\nbase_color = 0.8\nroughness = 0.3')
    outs = {}
    for flag in ("", "phong", "blinn", "pbr"):
        out = tmp_path / f"out{flag}.npy"
        r = run("render", path, "-o", out, *(("--illumination", flag) if flag else ()), cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        outs[flag] = np.load(out)
    np.testing.assert_array_equal(outs[""], outs["pbr"])
    assert np.abs(outs["phong"] - outs["pbr"]).max() > 0.05 and np.abs(outs["phong"] - outs["blinn"]).max() > 0.01
    r = run("render", path, "-o", tmp_path / "x.npy", "--illumination", "cook", cwd=tmp_path)
    assert r.returncode != 0 and "--illumination" in r.stderr and len(r.stderr.strip().splitlines()) <= 3


def test_with_illumination_sets_every_objects_material():
    from shadeview import Material, Object, Scene, make_primitive

    mesh = make_primitive("icosphere", subdivisions=1)
    scene = Scene(objects=(Object(mesh, Material(kd=(1, 0, 0))), Object(mesh)), material=Material(illumination="blinn"))
    assert scene.illuminations == ("phong", "blinn")
    pbr = scene.with_illumination("pbr")
    assert pbr.illuminations == ("pbr",) and pbr.objects[0].material.kd == (1, 0, 0)
    assert scene.with_illumination(None) is scene


def test_the_viewer_key_cycles_the_model_and_the_status_line_names_it():
    from shadeview import Scene, make_primitive
    from shadeview.viewer.state import ViewerState

    s = ViewerState.for_scene(Scene.from_mesh(make_primitive("icosphere", subdivisions=1)))
    seen = []
    for _ in range(4):
        seen.append(s.scene(32, 32).material.illumination)
        assert seen[-1] in s.status().split(" | ")
        assert s.press("/")
    assert seen == ["phong", "blinn", "pbr", "phong"]


# --- glTF files default to their own BRDF ---

def _gltf_ball(tmp_path, material):
    import trimesh

    from gltf_files import Gltf

    ball = trimesh.creation.icosphere(subdivisions=3)
    g = Gltf()
    prim = g.primitive(ball.vertices, ball.faces, NORMAL=ball.vertex_normals)
    prim["material"] = g.material(**material)
    g.node(mesh=g.mesh(prim))
    if "extensions" in material:
        g.doc["extensionsUsed"] = sorted(material["extensions"])
    return g.write_glb(tmp_path / "ball.glb")


GLTF_GOLD = {"pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.6, 0.2, 1.0], "metallicFactor": 0.8,
                                      "roughnessFactor": 0.35},
             "extensions": {"KHR_materials_ior": {"ior": 1.8}}}


def test_a_gltf_material_is_pbr_with_its_factors_and_matches_the_reference(tmp_path, renderer):
    from shadeview import Camera, RenderSettings, Scene

    path = _gltf_ball(tmp_path, GLTF_GOLD)
    scene = Scene.from_mesh(path)
    m = scene.material_of(scene.objects[0])
    assert m.illumination == "pbr" and (m.metallic, m.roughness, m.ior) == (0.8, 0.35, 1.8)
    np.testing.assert_allclose(m.base_color, np.round(np.array([0.9, 0.6, 0.2]) * 255) / 255, atol=1e-12)
    scene = scene.replace(lights=sphere_scene("mixed").lights, camera=Camera(eye=(0.0, 0.5, 3.2), fov=45),
                          render=RenderSettings(width=64, height=64))
    for shading in SHADINGS:
        compare_with_reference(renderer, scene, shading, p99=BOUNDS["pbr"][0], rmse=BOUNDS["pbr"][1],
                               min_covered=1500)


def test_the_classic_mapping_stays_as_illumination_phong(tmp_path, renderer):
    """A scene file's [material] illumination = "phong" (or --illumination phong) draws a glTF file with the
    classic mapping, byte for byte the picture of the file's material set to phong; an OBJ stays phong."""
    from shadeview import Scene

    path = _gltf_ball(tmp_path, GLTF_GOLD)
    (tmp_path / "classic.toml").write_text('[mesh]\npath = "ball.glb"\n[material]\nillumination = "phong"\n'
                                           '[render]\nwidth = 48\nheight = 48\n')
    classic = Scene.load(tmp_path / "classic.toml")
    m = classic.material_of(classic.objects[0])
    assert m.illumination == "phong" and m.kd != (1.0, 1.0, 1.0)  # the mapped kd = b·(1 − m)
    pbr = Scene.from_mesh(path).replace(render=classic.render)
    np.testing.assert_array_equal(renderer.render(classic, "phong"), renderer.render(pbr.with_illumination("phong"),
                                                                                     "phong"))
    assert np.abs(renderer.render(classic, "phong") - renderer.render(pbr, "phong")).max() > 0.02
    obj = Scene.from_mesh(Path(__file__).resolve().parent.parent / "meshes" / "cube.obj")
    assert set(obj.illuminations) == {"phong"}


# --- explain: the panel knows blinn's H and pbr's D, F and Vis ---

@pytest.mark.parametrize("material", ["blinn", "pbr", "pbr_metal"])
@pytest.mark.parametrize("shading", SHADINGS)
def test_the_panel_of_each_model_is_the_rendered_pixel(renderer, shading, material):
    """explain's sum is the frame's pixel, with a surface colour varying (C inside pbr's terms), and pbr's
    per-light D, F, Vis are Appendix B's typed above at the point the model evaluates."""
    from shadeview.lesson.explain import explain, lines

    scene = _coloured(sphere_scene("mixed", **MATERIALS[material]))
    frame = renderer.render_frame(scene, shading, face=True, mask=True)
    ys, xs = np.nonzero(frame.face >= 0)
    pick = np.random.default_rng(3).choice(len(xs), size=25, replace=False)
    errors = []
    for k in pick:
        x, y = int(xs[k]), int(ys[k])
        point = renderer.surface_at(scene, x, y, shading)
        e = explain(scene, point, shading)
        errors.append(float(np.abs(e.shown.output - frame.color[y, x]).max()))
        if material.startswith("pbr") and shading == "phong":
            m = e.shown
            for r in m.lights:
                if r.type == "ambient" or r.ndotl <= 0:
                    continue
                assert r.D is not None and r.F is not None and r.Vis is not None
                light = scene.lights[r.index]
                C = m.color
                mat = scene.material
                base = np.asarray(mat.base_color) * C
                typed = _spec_brdf_times_pi_nl(m.normal, r.L, m.view, base, mat.metallic, mat.roughness, mat.ior)
                np.testing.assert_allclose(r.diffuse + r.specular, np.asarray(light.intensity) * typed, rtol=1e-9,
                                           atol=1e-12)
    # measured worst 0.0026/255 (a metal, Gouraud), 0.0003/255 for the others
    assert max(errors) <= 0.005 / 255, np.max(errors) * 255
    text = "\n".join(lines(e))
    if material == "blinn":
        assert "N·H" in text and "R·V" not in text
    else:
        assert "D " in text and "Vis " in text and "F (" in text and "base_color" in text


@pytest.mark.parametrize("material", ["blinn", "pbr"])
def test_the_terms_add_up_to_the_render_in_each_model(renderer, material):
    """render --terms: Blinn–Phong's ambient, diffuse and specular; pbr's ambient and direct (its lobes have no
    coefficient to turn off apart), with the emission; linear and unclamped they add up to the sum."""
    from shadeview.lesson.terms import render_terms

    scene = sphere_scene("mixed", ke=(0.05, 0.02, 0.0), **MATERIALS[material])
    terms = render_terms(renderer, scene, "phong", clamp=False)
    want = ["ambient", "diffuse", "specular"] if material == "blinn" else ["ambient", "direct"]
    assert list(terms) == [*want, "emission", "sum"]
    parts = sum(v for k, v in terms.items() if k != "sum")
    np.testing.assert_allclose(parts, terms["sum"], atol=2e-6)
    assert all(terms[k].max() > 0.01 for k in want)
    if material == "pbr":  # the ambient term alone is the albedo's: the ambient-only render
        from shadeview import AmbientLight

        alone = renderer.render(scene.replace(lights=tuple(l for l in scene.lights if isinstance(l, AmbientLight)),
                                              material=dataclasses.replace(scene.material, ke=(0, 0, 0))),
                                "phong", clamp=False)
        np.testing.assert_array_equal(terms["ambient"], alone)
