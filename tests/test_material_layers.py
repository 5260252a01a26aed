"""glTF's material layers under ``pbr``: KHR_materials_sheen (a sheen over the base, the Charlie lobe and the
spec's albedo scaling) and KHR_materials_clearcoat (a GGX coat mixed in by c·F_c) in each of flat, Gouraud and
Phong shading against the float64 reference (tests/reference.py) under each light type; each layer at one point
against the extension's formulas typed here (not from the reference's code); the sheen's albedo table
(shadeview/core/sheen_albedo.py) against a fresh integration of its own; a material without a layer drawn as
before, byte for byte; a glTF file's layers, their pictures folded into the factors; explain's sum.

Bounds are about twice the largest error measured (llvmpipe, 96 × 96, every case below): see BOUNDS and
COAT_BOUNDS.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from checks import compare_with_reference, render_checked
from scenes import sphere_scene

SHADINGS = ["flat", "gouraud", "phong"]
LIGHTS = ["ambient", "directional", "point", "spot_smooth", "mixed"]
PBR = dict(illumination="pbr", metallic=0.0, roughness=0.6, base_color=(0.35, 0.2, 0.45))
SHEENS = {
    "velvet": dict(PBR, sheen_color=(0.9, 0.7, 0.8), sheen_roughness=0.5),
    "satin": dict(PBR, metallic=0.6, roughness=0.35, sheen_color=(0.3, 0.5, 0.4), sheen_roughness=0.15),
    "rough": dict(PBR, sheen_color=(1.0, 1.0, 1.0), sheen_roughness=1.0),
}
BOUNDS = (0.003 / 255, 0.0007 / 255)  # p99, RMSE; measured 0.0015/255 and 0.00032/255 (satin, mixed, Gouraud)
COAT_BOUNDS = (0.003 / 255, 0.002 / 255)  # measured 0.0011/255 p99 (over a sheen, Phong); RMSE 0.00096/255 (lacquer, Phong)


@pytest.mark.parametrize("lights", LIGHTS)
@pytest.mark.parametrize("material", sorted(SHEENS))
@pytest.mark.parametrize("shading", SHADINGS)
def test_a_sheen_sphere_matches_the_float64_reference(renderer, shading, material, lights):
    scene = sphere_scene(lights, **SHEENS[material])
    stats, frame, ref = compare_with_reference(renderer, scene, shading, p99=BOUNDS[0], rmse=BOUNDS[1],
                                               min_covered=3000)
    assert 0.02 < float(ref[frame.mask].mean()) < 0.98


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_sheen_changes_the_picture_and_none_is_the_base_byte_for_byte(renderer, shading):
    """Without a sheen colour the material compiles no sheen (no SHEEN define) and draws as it did; with one, the
    rim brightens (the sheen's grazing lobe) and the centre dims (the base's albedo scaling) or stays."""
    from shadeview.gpu.variants import key_for

    base = sphere_scene("mixed", **PBR)
    off = sphere_scene("mixed", **PBR, sheen_color=(0.0, 0.0, 0.0), sheen_roughness=0.7)
    assert "SHEEN" not in key_for(off, shading).defines()
    np.testing.assert_array_equal(renderer.render(off, shading), renderer.render(base, shading))
    on = sphere_scene("mixed", **SHEENS["velvet"])
    assert key_for(on, shading).defines()["SHEEN"] == 1
    assert np.abs(renderer.render(on, shading) - renderer.render(base, shading)).max() > 0.05


# --- KHR_materials_sheen's formulas, typed from the extension's text (not from tests/reference.py's code) ---

def _charlie_l(x, alpha):
    t = (1 - alpha) ** 2
    a = 21.5473 + (25.3245 - 21.5473) * t
    b = 3.82987 + (3.32435 - 3.82987) * t
    c = 0.19823 + (0.16801 - 0.19823) * t
    d = -1.97760 + (-1.27393 + 1.97760) * t
    e = -4.32054 + (-4.85967 + 4.32054) * t
    return a / (1 + b * x**c) + d * x + e


def _lambda_sheen(cos_theta, alpha):
    x = np.abs(np.asarray(cos_theta, float))
    small = np.exp(_charlie_l(np.minimum(x, 0.5), alpha))  # the branch abs(cosθ) < 0.5
    large = np.exp(2 * _charlie_l(0.5, alpha) - _charlie_l(np.clip(1 - x, 0, 1), alpha))
    return np.where(x < 0.5, small, large)


def _sheen_brdf(NdotL, NdotV, NdotH, sheen_roughness):
    """D_Charlie · V_Charlie (sheen colour 1), α = sheenRoughness², V clamped at 1 as the Sample Renderer's."""
    alpha = max(sheen_roughness**2, 1e-3)
    inv_r = 1 / alpha
    sin2h = np.maximum(1 - NdotH * NdotH, 0)
    D = (2 + inv_r) * sin2h ** (inv_r * 0.5) / (2 * math.pi)
    V = 1 / ((1 + _lambda_sheen(NdotV, alpha) + _lambda_sheen(NdotL, alpha)) * (4 * NdotV * NdotL))
    return D * np.minimum(V, 1.0)


def _sheen_albedo(mu, sheen_roughness, n=600):
    """E(μ) = ∫ f_sheen (N·L) dω_L over the hemisphere, a plain θ-φ grid (no importance sampling)."""
    th = (np.arange(n) + 0.5) / n * (math.pi / 2)
    ph = (np.arange(2 * n) + 0.5) / (2 * n) * (2 * math.pi)
    t, p = np.meshgrid(th, ph, indexing="ij")
    L = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)
    V = np.array([math.sqrt(1 - mu * mu), 0.0, mu])
    H = (L + V) / np.linalg.norm(L + V, axis=-1, keepdims=True)
    f = _sheen_brdf(np.cos(t), mu, H[..., 2], sheen_roughness)
    return float(np.sum(f * np.cos(t) * np.sin(t))) * (math.pi / 2 / n) * (2 * math.pi / (2 * n))


@pytest.mark.parametrize("case", range(3))
def test_the_sheen_term_is_the_extensions(renderer, case):
    """One big facet, flat-shaded, one directional light, unclamped: its colour is
    π·(f_sheen + f_base·(1 − max3(sheenColor)·max(E(N·V), E(N·L))))·(N·L)·Ip, typed from the extension, E
    integrated here afresh (the table's bilinear read is within 5·10⁻⁴ of it)."""
    from shadeview import Camera, DirectionalLight, Material, Mesh, RenderSettings, Scene
    from test_illumination import _spec_brdf_times_pi_nl

    tilt = [(0.0, 0.0, 1.0), (0.3, 0.2, 1.0), (-0.4, 0.1, 1.0)][case]
    light = [(-0.8, -0.2, -0.35), (0.5, -0.4, -0.8), (-0.2, 0.9, -0.3)][case]
    sheen_color = [(0.9, 0.6, 0.3), (0.4, 0.8, 0.8), (1.0, 1.0, 1.0)][case]
    sheen_roughness = [0.5, 0.6, 0.9][case]
    metallic, roughness, base = [(0.0, 0.7, (0.3, 0.2, 0.5)), (0.5, 0.4, (0.8, 0.5, 0.3)), (1.0, 0.6, (0.6, 0.6, 0.7))][case]
    n = np.asarray(tilt) / np.linalg.norm(tilt)
    u = np.cross(n, [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(n, u)
    corners = np.array([-2 * u - 2 * w, 2 * u - 2 * w, 2 * w])
    mesh = Mesh.from_arrays(corners, [[0, 1, 2]], normals="angle")
    centroid = corners.mean(axis=0)
    eye = centroid + 3.0 * np.array([0.1, 0.15, 1.0])
    Ip = np.array([1.3, 1.0, 0.8])
    material = Material(illumination="pbr", metallic=metallic, roughness=roughness, base_color=base,
                        sheen_color=sheen_color, sheen_roughness=sheen_roughness)
    scene = Scene(mesh=mesh, material=material, lights=(DirectionalLight(light, tuple(Ip)),),
                  camera=Camera(eye=tuple(eye), target=tuple(centroid), up=(0, 1, 0), fov=30),
                  render=RenderSettings(width=33, height=33))
    frame = render_checked(renderer, scene, "flat", clamp=False)
    assert frame.mask[16, 16]
    L = -np.asarray(light) / np.linalg.norm(light)
    V = (eye - centroid) / np.linalg.norm(eye - centroid)
    H = (L + V) / np.linalg.norm(L + V)
    NdotL, NdotV, NdotH = n @ L, n @ V, n @ H
    assert NdotL > 0.1 and NdotV > 0.1
    scaling = min(1 - max(sheen_color) * _sheen_albedo(NdotV, sheen_roughness),
                  1 - max(sheen_color) * _sheen_albedo(NdotL, sheen_roughness))
    f_sheen = np.asarray(sheen_color) * _sheen_brdf(NdotL, NdotV, NdotH, sheen_roughness)
    base_term = _spec_brdf_times_pi_nl(n, L, eye - centroid, base, metallic, roughness)
    expected = Ip * (math.pi * f_sheen * NdotL + base_term * scaling)
    sheen_part = Ip * math.pi * f_sheen * NdotL
    assert sheen_part.max() > 0.01 and scaling < 0.999
    # measured at most 9.5e-6 off (6e-5 of the value): float32, and the table's E against the fresh integral
    np.testing.assert_allclose(frame.color[16, 16], expected, rtol=1e-4, atol=2e-5)


# --- the sheen's albedo table ---

def test_the_sheen_table_is_its_integration():
    """The shipped nodes are sheen_albedo's integration (recomputed at a few), its stated error is small, and a
    bilinear read between nodes is within the interpolation error measured here of a plain θ-φ integral of the
    formulas typed above."""
    from shadeview.core import sheen_albedo as s

    tab = s.table()
    assert tab.shape == (s.SIZE, s.SIZE)
    for i, j in ((3, 5), (16, 16), (30, 2), (10, 31)):
        mu, r = i / (s.SIZE - 1), j / (s.SIZE - 1)
        np.testing.assert_allclose(tab[i, j], s.albedo(mu, r), atol=1e-12)
    with np.load(s.PATH) as data:
        assert float(data["error"]) < 1e-3  # 4.8e-4 measured
    for mu, r in ((0.37, 0.52), (0.81, 0.13), (0.15, 0.9), (0.6, 0.31), (0.22, 0.7)):
        read = float(np.interp(mu, np.linspace(0, 1, s.SIZE), s.row(r)))
        assert abs(read - _sheen_albedo(mu, r, n=300)) < 5e-4, (mu, r)  # 2.2e-4 measured


# --- the keys: scene files and glTF files ---

def test_a_scene_file_sets_the_sheen_of_a_pbr_material_and_nothing_else(tmp_path):
    from shadeview import Scene
    from test_illumination import _scene_file

    m = Scene.load(_scene_file(tmp_path, 'illumination = "pbr"\nsheen_color = [0.5, 0.4, 0.3]\n'
                                         'sheen_roughness = 0.6')).material
    assert (m.sheen_color, m.sheen_roughness) == ((0.5, 0.4, 0.3), 0.6)
    with pytest.raises(Exception, match="material.sheen_color: not read by illumination"):
        Scene.load(_scene_file(tmp_path, 'illumination = "phong"\nsheen_color = 0.5'))
    for bad, what in (('illumination = "pbr"\nsheen_color = [1.5, 0, 0]', "sheen_color"),
                      ('illumination = "pbr"\nsheen_roughness = 1.2', "sheen_roughness")):
        with pytest.raises(Exception, match=f"material.{what}"):
            Scene.load(_scene_file(tmp_path, bad))


def _sheen_ball(tmp_path, sheen, required=False):
    import trimesh

    from gltf_files import Gltf

    ball = trimesh.creation.icosphere(subdivisions=3)
    g = Gltf()
    prim = g.primitive(ball.vertices, ball.faces, NORMAL=ball.vertex_normals)
    ext = dict(sheen)
    for name in ("sheenColorTexture", "sheenRoughnessTexture"):
        if name in ext:  # two texels of each value: the picture's mean is their mean
            ext[name] = {"index": g.picture(np.asarray(ext[name], np.uint8).reshape(2, 2, -1))}
    prim["material"] = g.material(pbrMetallicRoughness={"baseColorFactor": [0.4, 0.25, 0.5, 1.0],
                                                        "metallicFactor": 0.0, "roughnessFactor": 0.7},
                                  extensions={"KHR_materials_sheen": ext})
    g.node(mesh=g.mesh(prim))
    g.doc["extensionsUsed"] = ["KHR_materials_sheen"]
    if required:
        g.doc["extensionsRequired"] = ["KHR_materials_sheen"]
    return g.write_glb(tmp_path / "ball.glb")


def test_a_gltf_sheen_is_read_with_its_pictures_means_and_matches_the_reference(tmp_path, renderer, capfd):
    from shadeview import Camera, RenderSettings, Scene
    from shadeview.core.srgb import decode

    colour = [[255, 128, 0], [0, 128, 255], [255, 128, 0], [0, 128, 255]]
    rough = [[0, 0, 0, 255], [0, 0, 0, 51], [0, 0, 0, 255], [0, 0, 0, 51]]
    path = _sheen_ball(tmp_path, {"sheenColorFactor": [0.9, 0.8, 0.6], "sheenRoughnessFactor": 0.5,
                                  "sheenColorTexture": colour, "sheenRoughnessTexture": rough}, required=True)
    scene = Scene.from_mesh(path)
    assert "KHR_materials_sheen" not in capfd.readouterr().err  # implemented: no warning names it
    m = scene.material_of(scene.objects[0])
    np.testing.assert_allclose(m.sheen_color, np.array([0.9, 0.8, 0.6]) * decode(np.array(colour) / 255).mean(0),
                               atol=1e-12)
    assert m.sheen_roughness == pytest.approx(0.5 * (1.0 + 0.2) / 2)
    scene = scene.replace(lights=sphere_scene("mixed").lights, camera=Camera(eye=(0.0, 0.5, 3.2), fov=45),
                          render=RenderSettings(width=64, height=64))
    for shading in SHADINGS:
        compare_with_reference(renderer, scene, shading, p99=BOUNDS[0], rmse=BOUNDS[1], min_covered=1500)
    plain = Scene.from_mesh(_sheen_ball(tmp_path, {}))
    assert plain.material_of(plain.objects[0]).sheen_color == (0.0, 0.0, 0.0)  # the extension's default: none


@pytest.mark.parametrize("material", ["velvet", "satin"])
@pytest.mark.parametrize("shading", SHADINGS)
def test_explains_sum_with_a_sheen_is_the_rendered_pixel(renderer, shading, material):
    """explain's pbr terms carry the sheen (its lobe with the specular term, the base scaled): their sum is the
    frame's pixel, a surface colour varying."""
    from shadeview.lesson.explain import explain
    from test_illumination import _coloured

    scene = _coloured(sphere_scene("mixed", **SHEENS[material]))
    frame = renderer.render_frame(scene, shading, face=True, mask=True)
    ys, xs = np.nonzero(frame.face >= 0)
    pick = np.random.default_rng(5).choice(len(xs), size=25, replace=False)
    errors = []
    for k in pick:
        x, y = int(xs[k]), int(ys[k])
        e = explain(scene, renderer.surface_at(scene, x, y, shading), shading)
        errors.append(float(np.abs(e.shown.output - frame.color[y, x]).max()))
    assert max(errors) <= 0.005 / 255, np.max(errors) * 255


# --- KHR_materials_clearcoat ---

COATS = {
    "lacquer": dict(PBR, roughness=0.8, clearcoat=1.0, clearcoat_roughness=0.15),
    "half": dict(PBR, metallic=0.7, roughness=0.5, base_color=(0.8, 0.5, 0.2), clearcoat=0.5,
                 clearcoat_roughness=0.4),
    "over_sheen": dict(SHEENS["velvet"], clearcoat=0.8, clearcoat_roughness=0.25),
}


@pytest.mark.parametrize("lights", LIGHTS)
@pytest.mark.parametrize("material", sorted(COATS))
@pytest.mark.parametrize("shading", SHADINGS)
def test_a_clear_coated_sphere_matches_the_float64_reference(renderer, shading, material, lights):
    scene = sphere_scene(lights, **COATS[material])
    stats, frame, ref = compare_with_reference(renderer, scene, shading, p99=COAT_BOUNDS[0], rmse=COAT_BOUNDS[1],
                                               min_covered=3000)
    assert 0.02 < float(ref[frame.mask].mean()) < 0.98


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_coat_changes_the_picture_and_none_is_the_base_byte_for_byte(renderer, shading):
    from shadeview.gpu.variants import key_for

    base = sphere_scene("mixed", **PBR)
    off = sphere_scene("mixed", **PBR, clearcoat=0.0, clearcoat_roughness=0.3)
    assert "CLEARCOAT" not in key_for(off, shading).defines()
    np.testing.assert_array_equal(renderer.render(off, shading), renderer.render(base, shading))
    on = sphere_scene("mixed", **COATS["lacquer"])
    assert key_for(on, shading).defines()["CLEARCOAT"] == 1
    assert np.abs(renderer.render(on, shading) - renderer.render(sphere_scene("mixed", **dict(
        COATS["lacquer"], clearcoat=0.0)), shading)).max() > 0.05


@pytest.mark.parametrize("case", range(3))
def test_the_clearcoat_term_is_the_extensions(renderer, case):
    """One big facet, flat-shaded, one directional light, unclamped: mix(material, D_c·Vis_c, c·F_c) with
    F_c = 0.04 + 0.96·(1 − |V·N|)⁵ and D_c, Vis_c Appendix B's of α = clearcoatRoughness², typed here."""
    from shadeview import Camera, DirectionalLight, Material, Mesh, RenderSettings, Scene
    from test_illumination import _spec_brdf_times_pi_nl

    tilt = [(0.0, 0.0, 1.0), (0.3, 0.2, 1.0), (-0.4, 0.1, 1.0)][case]
    coat, coat_rough = [(1.0, 0.3), (0.5, 0.6), (0.8, 0.45)][case]
    metallic, roughness, base = [(0.0, 0.7, (0.3, 0.2, 0.5)), (0.5, 0.4, (0.8, 0.5, 0.3)), (1.0, 0.6, (0.6, 0.6, 0.7))][case]
    n = np.asarray(tilt) / np.linalg.norm(tilt)
    u = np.cross(n, [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(n, u)
    corners = np.array([-2 * u - 2 * w, 2 * u - 2 * w, 2 * w])
    mesh = Mesh.from_arrays(corners, [[0, 1, 2]], normals="angle")
    centroid = corners.mean(axis=0)
    eye = centroid + 3.0 * np.array([0.1, 0.15, 1.0])
    v = (eye - centroid) / np.linalg.norm(eye - centroid)
    # the light near the eye's mirror image, so that the coat's highlight is at the facet's centroid
    light = tuple(-(2 * (n @ v) * n - v + np.array([[0.05, -0.03, 0.0], [-0.08, 0.1, 0.0], [0.0, 0.15, 0.1]][case])))
    Ip = np.array([1.3, 1.0, 0.8])
    material = Material(illumination="pbr", metallic=metallic, roughness=roughness, base_color=base,
                        clearcoat=coat, clearcoat_roughness=coat_rough)
    scene = Scene(mesh=mesh, material=material, lights=(DirectionalLight(light, tuple(Ip)),),
                  camera=Camera(eye=tuple(eye), target=tuple(centroid), up=(0, 1, 0), fov=30),
                  render=RenderSettings(width=33, height=33))
    frame = render_checked(renderer, scene, "flat", clamp=False)
    assert frame.mask[16, 16]
    L = -np.asarray(light) / np.linalg.norm(light)
    V = (eye - centroid) / np.linalg.norm(eye - centroid)
    H = (L + V) / np.linalg.norm(L + V)
    NdotL, NdotV, NdotH = n @ L, n @ V, n @ H
    a = coat_rough**2
    D = a * a / (math.pi * (NdotH**2 * (a * a - 1) + 1) ** 2)
    G = 1 / ((NdotL + math.sqrt(a * a + (1 - a * a) * NdotL**2)) * (NdotV + math.sqrt(a * a + (1 - a * a) * NdotV**2)))
    fresnel = 0.04 + (1 - 0.04) * (1 - abs(NdotV)) ** 5
    weight = coat * fresnel
    material_term = _spec_brdf_times_pi_nl(n, L, eye - centroid, base, metallic, roughness)  # π·f·(N·L)
    expected = Ip * (material_term * (1 - weight) + weight * math.pi * D * G * NdotL)
    assert (Ip * weight * math.pi * D * G * NdotL).max() > 0.01
    np.testing.assert_allclose(frame.color[16, 16], expected, rtol=1e-4, atol=2e-5)


def test_a_scene_file_sets_the_coat_of_a_pbr_material(tmp_path):
    from shadeview import Scene
    from test_illumination import _scene_file

    m = Scene.load(_scene_file(tmp_path, 'illumination = "pbr"\nclearcoat = 0.7\nclearcoat_roughness = 0.2')).material
    assert (m.clearcoat, m.clearcoat_roughness) == (0.7, 0.2)
    with pytest.raises(Exception, match="material.clearcoat: not read by illumination"):
        Scene.load(_scene_file(tmp_path, 'illumination = "blinn"\nclearcoat = 0.5'))
    for bad, what in (('illumination = "pbr"\nclearcoat = 1.5', "clearcoat"),
                      ('illumination = "pbr"\nclearcoat_roughness = -0.2', "clearcoat_roughness")):
        with pytest.raises(Exception, match=f"material.{what}"):
            Scene.load(_scene_file(tmp_path, bad))


def _coat_ball(tmp_path, coat):
    import trimesh

    from gltf_files import Gltf

    ball = trimesh.creation.icosphere(subdivisions=3)
    g = Gltf()
    prim = g.primitive(ball.vertices, ball.faces, NORMAL=ball.vertex_normals)
    ext = dict(coat)
    for name in ("clearcoatTexture", "clearcoatRoughnessTexture"):
        if name in ext:
            ext[name] = {"index": g.picture(np.asarray(ext[name], np.uint8).reshape(2, 2, 3))}
    prim["material"] = g.material(pbrMetallicRoughness={"baseColorFactor": [0.6, 0.1, 0.1, 1.0],
                                                        "metallicFactor": 0.0, "roughnessFactor": 0.8},
                                  extensions={"KHR_materials_clearcoat": ext})
    g.node(mesh=g.mesh(prim))
    g.doc["extensionsUsed"] = g.doc["extensionsRequired"] = ["KHR_materials_clearcoat"]
    return g.write_glb(tmp_path / "coat.glb")


def test_a_gltf_clearcoat_is_read_with_its_pictures_means_and_matches_the_reference(tmp_path, renderer, capfd):
    from shadeview import Camera, RenderSettings, Scene

    weight = [[255, 0, 0], [51, 255, 255], [255, 0, 0], [51, 255, 255]]  # red: mean 0.6
    rough = [[0, 255, 0], [255, 102, 255], [0, 255, 0], [255, 102, 255]]  # green: mean 0.7
    path = _coat_ball(tmp_path, {"clearcoatFactor": 0.9, "clearcoatRoughnessFactor": 0.5,
                                 "clearcoatTexture": weight, "clearcoatRoughnessTexture": rough})
    scene = Scene.from_mesh(path)
    assert "KHR_materials_clearcoat" not in capfd.readouterr().err  # implemented: no warning names it
    m = scene.material_of(scene.objects[0])
    assert m.clearcoat == pytest.approx(0.9 * 0.6) and m.clearcoat_roughness == pytest.approx(0.5 * 0.7)
    scene = scene.replace(lights=sphere_scene("mixed").lights, camera=Camera(eye=(0.0, 0.5, 3.2), fov=45),
                          render=RenderSettings(width=64, height=64))
    for shading in SHADINGS:
        compare_with_reference(renderer, scene, shading, p99=COAT_BOUNDS[0], rmse=COAT_BOUNDS[1], min_covered=1500)
    plain = Scene.from_mesh(_coat_ball(tmp_path, {}))
    assert plain.material_of(plain.objects[0]).clearcoat == 0.0  # the extension's default: no coat


@pytest.mark.parametrize("material", ["lacquer", "over_sheen"])
@pytest.mark.parametrize("shading", SHADINGS)
def test_explains_sum_with_a_coat_is_the_rendered_pixel(renderer, shading, material):
    from shadeview.lesson.explain import explain
    from test_illumination import _coloured

    scene = _coloured(sphere_scene("mixed", **COATS[material]))
    frame = renderer.render_frame(scene, shading, face=True, mask=True)
    ys, xs = np.nonzero(frame.face >= 0)
    pick = np.random.default_rng(7).choice(len(xs), size=25, replace=False)
    errors = []
    for k in pick:
        x, y = int(xs[k]), int(ys[k])
        e = explain(scene, renderer.surface_at(scene, x, y, shading), shading)
        errors.append(float(np.abs(e.shown.output - frame.color[y, x]).max()))
    assert max(errors) <= 0.005 / 255, np.max(errors) * 255


def test_the_most_lights_a_layered_material_passes_compile_and_one_more_is_refused(egl_renderer):
    """The layers' rows are counted beside the lights (limits.layer_components): at the bound the GL's own linker
    takes a sheen and a coat under an ambient light, one directional light more is refused in our words."""
    import dataclasses

    from shadeview import AmbientLight
    from shadeview.core.errors import ShadeviewError
    from shadeview.gpu import limits
    from test_limits import _lit

    have, _ = egl_renderer._light_limit.limit
    layered = dict(COATS["over_sheen"])

    def scene(n):
        s = _lit(n)
        return s.replace(material=dataclasses.replace(s.material, **layered),
                         lights=(*s.lights, AmbientLight((0.2, 0.2, 0.2))))
    key = limits.lit_key(scene(1))
    assert key.sheen and key.clearcoat and limits.layer_components(key) == 2 * 32 * limits.SLOT
    most = (have - limits.RESERVED_COMPONENTS - limits.layer_components(key)) // (2 * limits.SLOT)
    assert egl_renderer.render_image(scene(most)).max() > 0
    with pytest.raises(ShadeviewError, match=rf"at most {most:,} directional lights fit"):
        egl_renderer.render_image(scene(most + 1))
