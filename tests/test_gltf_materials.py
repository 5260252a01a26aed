"""glTF materials as their authors meant them (README's derivation below the mapping table): a metal shows its
base colour under the ambient light and in its highlight, a dielectric its diffuse colour, a file that leaves
metallicFactor out (glTF's default 1) is not black, KHR_materials_pbrSpecularGlossiness maps as stated, and a
normalTexture bends Phong's normal as the reference does. Every file is built here with ``gltf_files``."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import trimesh

from checks import TEX_P99, TEX_RMSE, compare_with_reference
from gltf_files import Gltf
from scenes import LIGHT_SETS
from scenes import BUMP_VIEW as PLANE_VIEW
from scenes import bump_map, plane
from shadeview import AmbientLight, Camera, PointLight, RenderSettings, Scene
from shadeview.core.errors import ShadeviewWarning
from shadeview.io.loaders import load_parts

BALL = trimesh.creation.icosphere(subdivisions=3)
GOLD = (0.9, 0.6, 0.2)
GOLD_8 = np.round(np.array(GOLD) * 255) / 255  # the loader keeps the factor in 8 bits, as trimesh did
VIEW = Camera(eye=(0.0, 0.0, 3.2), target=(0.0, 0.0, 0.0), fov=45)
AMBIENT = (AmbientLight((0.5, 0.5, 0.5)),)
LAMP = (PointLight(position=(1.5, 1.5, 3.0)),)


def _ball_file(path, material=None, uvs=False, picture=None, used=()):
    """A glTF of the unit icosphere with ``material`` (a dict, or none), TEXCOORD_0 where ``uvs``, a solid
    ``picture`` as textures[0] where given, and ``used`` as its extensionsUsed."""
    g = Gltf()
    attrs = {"NORMAL": BALL.vertex_normals}
    if uvs:
        attrs["TEXCOORD_0"] = np.c_[0.5 + 0.5 * BALL.vertices[:, 0], 0.5 - 0.5 * BALL.vertices[:, 1]]
    prim = g.primitive(BALL.vertices, BALL.faces, **attrs)
    if picture is not None:
        g.picture(picture)
    if material is not None:
        prim["material"] = g.material(**material)
    g.node(mesh=g.mesh(prim))
    if used:
        g.doc["extensionsUsed"] = list(used)
    return g.write_glb(path)


def _scene(path, lights):
    # Linear output (srgb = false), so that the lit values are the mapping's own numbers; colour management
    # has its own tests (test_color_management.py). The classic mapping, which a glTF file's default
    # (illumination "pbr", tests/test_illumination.py) leaves beside it for illumination = "phong".
    return Scene.from_mesh(path).replace(lights=lights, camera=VIEW,
                                         render=RenderSettings(width=64, height=64, srgb=False)).with_illumination("phong")


def _metal(tmp_path, **pbr):
    return _ball_file(tmp_path / "metal.glb", {"pbrMetallicRoughness": {"baseColorFactor": [*GOLD, 1.0], **pbr}})


@pytest.mark.parametrize("shading", ["flat", "phong"])
def test_a_metal_under_ambient_light_shows_its_base_colour(tmp_path, renderer, shading):
    scene = _scene(_metal(tmp_path, metallicFactor=1.0, roughnessFactor=0.4), AMBIENT)
    m = scene.material_of(scene.objects[0])
    np.testing.assert_allclose(m.ka, GOLD_8, atol=1e-12)
    _, frame, _ = compare_with_reference(renderer, scene, shading, min_covered=1500)
    np.testing.assert_allclose(frame.color[frame.mask], np.broadcast_to(GOLD_8 * 0.5, (frame.mask.sum(), 3)),
                               atol=1.5 / 255)


def test_a_metals_highlight_takes_its_base_colour(tmp_path, renderer):
    scene = _scene(_metal(tmp_path, metallicFactor=1.0, roughnessFactor=0.5), LAMP)
    m = scene.material_of(scene.objects[0])
    np.testing.assert_allclose(m.kd, 0.0, atol=1e-12)  # a metal scatters no light diffusely
    np.testing.assert_allclose(m.ks, GOLD_8, atol=1e-12)
    _, frame, _ = compare_with_reference(renderer, scene, "phong", min_covered=1500)
    lit = frame.color[frame.mask]
    peak = lit[lit.sum(axis=1).argmax()]
    assert peak.sum() > 0.5, "no highlight"
    np.testing.assert_allclose(peak / peak.sum(), GOLD_8 / GOLD_8.sum(), atol=0.01)  # b's hue, not white


def test_a_file_without_metallic_factor_is_not_black(tmp_path, renderer):
    path = _metal(tmp_path)  # glTF's defaults: metalness 1, roughness 1
    scene = Scene.from_mesh(path).replace(render=RenderSettings(width=64, height=64))  # the default lights
    _, frame, _ = compare_with_reference(renderer, scene, "phong", min_covered=1000)
    assert frame.color[frame.mask].mean(axis=0).min() > 0.05, "a default-metal file rendered black"


def test_a_dielectric_keeps_its_diffuse_colour(tmp_path, renderer):
    path = _ball_file(tmp_path / "plastic.glb", {"pbrMetallicRoughness": {"baseColorFactor": [*GOLD, 1.0],
                                                                          "metallicFactor": 0.0}})
    (part,) = load_parts(path)
    np.testing.assert_allclose(part.material.kd, GOLD_8, atol=1e-12)
    np.testing.assert_allclose(part.material.ka, GOLD_8, atol=1e-12)
    np.testing.assert_allclose(part.material.ks, 0.04, atol=1e-12)  # a white highlight
    compare_with_reference(renderer, _scene(path, AMBIENT + LAMP), "phong", min_covered=1500)


def test_specular_glossiness_maps_as_stated(tmp_path, renderer):
    sg = {"diffuseFactor": [0.2, 0.5, 0.8, 1.0], "specularFactor": [0.3, 0.3, 0.1], "glossinessFactor": 0.6,
          "diffuseTexture": {"index": 0}}
    material = {"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.0, 0.0, 1.0], "metallicFactor": 1.0},
                "extensions": {"KHR_materials_pbrSpecularGlossiness": sg}}
    path = _ball_file(tmp_path / "sg.glb", material, uvs=True, picture=(250, 200, 120),
                      used=["KHR_materials_pbrSpecularGlossiness"])
    with warnings.catch_warnings():
        warnings.simplefilter("error", ShadeviewWarning)  # implemented: no "ignored extension" line
        (part,) = load_parts(path)
    np.testing.assert_allclose(part.material.kd, [0.2, 0.5, 0.8], atol=1e-12)
    np.testing.assert_allclose(part.material.ka, [0.2, 0.5, 0.8], atol=1e-12)
    np.testing.assert_allclose(part.material.ks, [0.3, 0.3, 0.1], atol=1e-12)
    rough = 1.0 - 0.6
    assert part.material.shininess == pytest.approx((2 / rough**4 - 2) / 4, rel=1e-6)
    # The file's pbr reads the pictures converted to metallic-roughness (tests/test_gltf_specgloss.py); phong
    # reads the diffuse picture itself, as before the conversion.
    scene = _scene(path, AMBIENT + LAMP)
    assert tuple(scene.objects[0].texture.image[0, 0]) == (250, 200, 120)
    np.testing.assert_array_equal(part.texture.image, scene.objects[0].material_maps.textures[1].image)
    compare_with_reference(renderer, scene, "phong", p99=TEX_P99, rmse=TEX_RMSE, min_covered=1500)


def test_specular_glossiness_defaults(tmp_path):
    path = _ball_file(tmp_path / "sg.glb", {"extensions": {"KHR_materials_pbrSpecularGlossiness": {}}},
                      used=["KHR_materials_pbrSpecularGlossiness"])
    (part,) = load_parts(path)
    np.testing.assert_allclose(part.material.kd, 1.0)
    np.testing.assert_allclose(part.material.ks, 1.0)
    assert part.material.shininess == 1e4  # glossiness 1: roughness 0, the sharpest lobe the rule allows


def _bumped_plane_file(path, normal_texture=True, scale=None):
    """test_normal_maps's plane and bump as a glTF: its normalTexture (with ``scale``) on TEXCOORD_0."""
    mesh = plane()
    g = Gltf()
    uv = np.c_[mesh.uvs[:, 0], 1.0 - mesh.uvs[:, 1]]  # glTF's v runs down the picture
    prim = g.primitive(mesh.positions, mesh.faces, NORMAL=mesh.vertex_normals, TEXCOORD_0=uv)
    material = {"pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.45}}
    if normal_texture:
        material["normalTexture"] = {"index": g.picture(bump_map().image),
                                     **({} if scale is None else {"scale": scale})}
    prim["material"] = g.material(**material)
    g.node(mesh=g.mesh(prim))
    return g.write_glb(path)


def _plane_scene(path):
    return Scene.from_mesh(path).replace(lights=LIGHT_SETS["mixed"], camera=PLANE_VIEW,
                                         render=RenderSettings(width=96, height=96, srgb=False))


@pytest.mark.parametrize("scale", [None, 2.0])
def test_a_gltf_normal_texture_bends_phong_as_the_reference(tmp_path, renderer, scale):
    path = _bumped_plane_file(tmp_path / "bumped.glb", scale=scale)
    (part,) = load_parts(path)
    np.testing.assert_array_equal(part.normal_map.image, bump_map().image)
    assert part.normal_scale == (1.0 if scale is None else scale)
    scene = _plane_scene(path)
    assert scene.objects[0].normal_map is not None and scene.objects[0].normal_scale == part.normal_scale
    _, frame, _ = compare_with_reference(renderer, scene, "phong", p99=TEX_P99, rmse=TEX_RMSE, min_covered=4000)
    smooth = renderer.render(_plane_scene(_bumped_plane_file(tmp_path / "smooth.glb", normal_texture=False)), "phong")
    assert np.abs(frame.color - smooth)[frame.mask].mean() > 0.01  # the bump shows


def _bumped_plane_obj(folder, mtl_lines):
    """test_normal_maps's plane as an OBJ beside an MTL of one material ``m`` holding ``mtl_lines``, and the
    bump's normal map as n.png."""
    from PIL import Image

    mesh = plane()
    Image.fromarray(bump_map().image).save(folder / "n.png")
    (folder / "p.mtl").write_text("newmtl m\nKd 0.8 0.8 0.8\nKs 0.5 0.5 0.5\nNs 40\n" + "".join(f"{x}\n" for x in mtl_lines))
    lines = ["mtllib p.mtl", "usemtl m"]
    lines += [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in mesh.positions]
    lines += [f"vt {u:.17g} {v:.17g}" for u, v in mesh.uvs]
    lines += [f"vn {x:.17g} {y:.17g} {z:.17g}" for x, y, z in mesh.vertex_normals]
    lines += ["f " + " ".join(f"{i + 1}/{i + 1}/{i + 1}" for i in face) for face in mesh.faces]
    path = folder / "p.obj"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_an_mtl_norm_map_bends_phong_as_the_reference(tmp_path, renderer):
    path = _bumped_plane_obj(tmp_path, ["norm -bm 0.5 n.png"])
    (part,) = load_parts(path)
    np.testing.assert_array_equal(part.normal_map.image, bump_map().image)
    assert part.normal_scale == 0.5
    scene = _plane_scene(path)
    _, frame, _ = compare_with_reference(renderer, scene, "phong", p99=TEX_P99, rmse=TEX_RMSE, min_covered=4000)
    smooth = renderer.render(_plane_scene(_bumped_plane_obj(tmp_path, [])), "phong")
    assert np.abs(frame.color - smooth)[frame.mask].mean() > 0.005  # the bump shows


def test_an_mtl_bump_map_is_a_height_map_skipped_with_a_warning(tmp_path):
    path = _bumped_plane_obj(tmp_path, ["map_Bump n.png"])
    with pytest.warns(ShadeviewWarning, match="bump \\(height\\) maps of m are skipped"):
        (part,) = load_parts(path)
    assert part.normal_map is None


def _tangent_plane_file(path, tangents, **node):
    """The bumped plane of ``_bumped_plane_file`` with ``tangents`` as its TANGENT (None: none), under ``node``."""
    mesh = plane()
    g = Gltf()
    attrs = {"NORMAL": mesh.vertex_normals, "TEXCOORD_0": np.c_[mesh.uvs[:, 0], 1.0 - mesh.uvs[:, 1]]}
    if tangents is not None:
        attrs["TANGENT"] = tangents
    prim = g.primitive(mesh.positions, mesh.faces, **attrs)
    prim["material"] = g.material(pbrMetallicRoughness={"metallicFactor": 0.0, "roughnessFactor": 0.45},
                                  normalTexture={"index": g.picture(bump_map().image)})
    g.node(mesh=g.mesh(prim), **node)
    return g.write_glb(path)


def test_a_files_tangents_are_kept_and_used(tmp_path, renderer):
    computed = plane().tangents  # +x with w = +1 on the plane
    same = _tangent_plane_file(tmp_path / "same.glb", computed)
    (part,) = load_parts(same)
    np.testing.assert_allclose(part.mesh.tangents, computed, atol=1e-7)
    compare_with_reference(renderer, _plane_scene(same), "phong", p99=TEX_P99, rmse=TEX_RMSE, min_covered=4000)
    flipped = computed * [1, 1, 1, -1]  # the file says the bitangent runs the other way
    other = _tangent_plane_file(tmp_path / "flipped.glb", flipped)
    (part,) = load_parts(other)
    np.testing.assert_array_equal(part.mesh.tangents[:, 3], -1.0)
    a, b = renderer.render(_plane_scene(same), "phong"), renderer.render(_plane_scene(other), "phong")
    assert np.abs(a - b).max() > 0.01, "the file's w was not used"


def test_a_mirroring_node_mirrors_the_files_tangents_and_turns_w(tmp_path):
    computed = plane().tangents
    (part,) = load_parts(_tangent_plane_file(tmp_path / "m.glb", computed, scale=[-1.0, 1.0, 1.0]))
    np.testing.assert_allclose(part.mesh.tangents, np.tile([-1.0, 0.0, 0.0, -1.0], (len(computed), 1)), atol=1e-7)
    np.testing.assert_allclose(part.mesh.transformed(np.diag([-1.0, 1.0, 1.0, 1.0])).tangents, computed, atol=1e-7)


def test_unfit_tangents_are_computed_with_a_warning_and_refused_by_from_arrays(tmp_path):
    from shadeview import Mesh
    from shadeview.core.errors import MeshError

    bad = plane().tangents * [2, 2, 2, 1]
    with pytest.warns(ShadeviewWarning, match="TANGENT holds vectors that are not unit"):
        (part,) = load_parts(_tangent_plane_file(tmp_path / "bad.glb", bad))
    np.testing.assert_allclose(part.mesh.tangents, plane().tangents, atol=1e-7)
    m = plane()
    with pytest.raises(MeshError, match="tangents must have unit xyz"):
        Mesh.from_arrays(m.positions, m.faces, uvs=m.uvs, tangents=bad)


def test_an_inside_out_mesh_turned_round_turns_its_files_w():
    from shadeview import Mesh, make_primitive

    s = make_primitive("uvsphere", segments=24, rings=12)
    t = s.tangents
    inside_out = Mesh.from_arrays(s.positions, s.faces[:, [0, 2, 1]], uvs=s.uvs, tangents=t)
    np.testing.assert_array_equal(inside_out.faces, s.faces)  # turned round: the normals face out again
    np.testing.assert_allclose(inside_out.tangents, t * [1, 1, 1, -1], atol=1e-12)  # w turned with them
