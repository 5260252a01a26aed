"""glTF's metallic-roughness and occlusion pictures read per texel under ``pbr`` (material_maps_pars.glsl):
per pixel in Phong, per vertex in Gouraud, at each facet's centroid in flat, against the float64 reference
(tests/reference.py's ``texel_material``), on a sphere whose picture is half metal, half dielectric; and a glTF
file's picture reaches the object instead of being averaged into one value a material.

Bounds are about twice the largest error measured (llvmpipe, 96 × 96, the cases below): see BOUNDS.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from checks import render_checked
from reference import error_stats, render_reference
from scenes import SHADINGS, sphere_scene
from shadeview import AmbientLight, Material, Mesh, Object, make_primitive
from shadeview.model.texture import MaterialMaps, Texture

# Measured (llvmpipe, 96 × 96, the cases below, inside the silhouette's margin): p99 0.00023/255, RMSE
# 0.00005/255 (Phong under the mixed lights), max 0.00077/255.
BOUNDS = (0.0005 / 255, 0.0001 / 255)  # p99, RMSE
BASE = (0.9, 0.55, 0.2)
MATERIAL = Material(illumination="pbr", base_color=BASE, metallic=1.0, roughness=0.9)


def ball(colored=False) -> Mesh:
    """An icosphere with texture coordinates projected along z, u = (x + 1)/2, v = (y + 1)/2: no seam, and
    nearly affine on the screen from the front, so the GL reads the picture's level 0 where the reference does.
    ``colored``: with vertex colours, so a surface colour combines the sums per pixel (the metallic travels
    from the vertex stage beside them in flat and Gouraud)."""
    s = make_primitive("icosphere", subdivisions=3, normals="exact")
    uvs = (s.positions[:, :2] + 1.0) / 2.0
    colors = np.clip(0.6 + 0.4 * s.positions * [0.9, -0.7, 0.8], 0.0, 1.0) if colored else None
    return Mesh.from_arrays(s.positions, s.faces, normals="exact", file_normals=s.vertex_normals, uvs=uvs,
                            colors=colors)


def split_picture(n=16) -> np.ndarray:
    """ORM packed as glTF files often pack it: B (metallic) 1 on the left half (u < 0.5), 0 on the right;
    G (roughness) rising from 0.25 to 0.85 bottom to top; R (occlusion) falling from 1 to 0.2 left to right."""
    img = np.zeros((n, n, 3))
    img[:, : n // 2, 2] = 1.0
    img[:, :, 1] = np.linspace(0.85, 0.25, n)[:, None]  # row 0 is the top
    img[:, :, 0] = np.linspace(1.0, 0.2, n)[None, :]
    return np.round(img * 255).astype(np.uint8)


def maps(occlusion=True, strength=0.8) -> MaterialMaps:
    t = Texture(split_picture(), "clamp", "clamp")
    return MaterialMaps(t, t if occlusion else None, strength)


def scene(lights="mixed", material_maps=None, material=MATERIAL, colored=False):
    base = sphere_scene(lights)
    obj = Object(ball(colored), material, material_maps=material_maps if material_maps is not None else maps())
    return base.replace(mesh=None, objects=(obj,))


@pytest.mark.parametrize("lights,colored", [("ambient", False), ("mixed", False), ("mixed", True)])
@pytest.mark.parametrize("shading", SHADINGS)
def test_a_half_metal_picture_matches_the_reference(renderer, shading, lights, colored):
    stats = compare_inside(renderer, scene(lights, colored=colored), shading)
    assert stats["p99"] <= BOUNDS[0] and stats["rmse"] <= BOUNDS[1], stats


def compare_inside(renderer, s, shading, margin=4):
    """The error against the reference over the covered pixels that show the ray cast's facet, ``margin``
    pixels in from the silhouette: there the projected coordinates shrink, the GL's texture() reads a
    coarser mip level of the picture (Phong) where the reference reads level 0, and across the metal's edge
    that is a different colour (measured: 9 pixels of 4,700 off by up to 0.1 at 96 × 96)."""
    frame = render_checked(renderer, s, shading, face=True)
    ref, covered, ref_face, _ = render_reference(s, shading)
    both = frame.mask & covered
    assert both.sum() >= 3000 and float((frame.mask != covered).mean()) <= 0.002
    inside = both.copy()
    for _ in range(margin):
        inside[1:-1, 1:-1] &= inside[:-2, 1:-1] & inside[2:, 1:-1] & inside[1:-1, :-2] & inside[1:-1, 2:]
    stats = error_stats(frame.color, ref, inside & (frame.face == ref_face))
    return stats


def _gltf_ball(tmp_path, occlusion=True):
    from gltf_files import Gltf

    mesh = ball()
    g = Gltf()
    uv = np.c_[mesh.uvs[:, 0], 1.0 - mesh.uvs[:, 1]]  # glTF's v runs down the picture
    prim = g.primitive(mesh.positions, mesh.faces, NORMAL=mesh.vertex_normals, TEXCOORD_0=uv)
    packed = g.picture(split_picture(), sampler={"wrapS": 33071, "wrapT": 33071})
    pbr = {"baseColorFactor": [*BASE, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.9,
           "metallicRoughnessTexture": {"index": packed}}
    prim["material"] = g.material(pbrMetallicRoughness=pbr, **(
        {"occlusionTexture": {"index": packed, "strength": 0.8}} if occlusion else {}))
    g.node(mesh=g.mesh(prim))
    return g.write_glb(tmp_path / "orm.glb")


def _file_scene(path, lights):
    from shadeview import Scene

    base = sphere_scene(lights)
    return Scene.from_mesh(path).replace(lights=base.lights, camera=base.camera, render=base.render)


def test_a_gltf_files_pictures_are_read_per_texel_not_averaged(tmp_path, renderer):
    s = _file_scene(_gltf_ball(tmp_path), "ambient")
    obj = s.objects[0]
    m = s.material_of(obj)
    # The factors alone: the picture's mean (metallic 0.5) is no longer folded into the material.
    assert (m.illumination, m.metallic, m.roughness) == ("pbr", 1.0, 0.9)
    np.testing.assert_array_equal(obj.material_maps.metallic_roughness.image, split_picture())
    assert obj.material_maps.occlusion is obj.material_maps.metallic_roughness
    assert obj.material_maps.occlusion_strength == 0.8
    for shading in SHADINGS:
        stats = compare_inside(renderer, s, shading)
        assert stats["p99"] <= BOUNDS[0] and stats["rmse"] <= BOUNDS[1], stats
    # Under a white ambient light the metal half shows its base colour's hue (a metal's ambient is f0·A + B,
    # f0 = base, the grey B small at this roughness; measured 0.003 off); averaged (metallic 0.5
    # everywhere), the white specular of the dielectric part pales it everywhere (measured 0.1 off).
    white = s.replace(lights=(AmbientLight(1.0),))
    averaged = dataclasses.replace(obj, material_maps=None, material=dataclasses.replace(m, metallic=0.5))
    hue = np.asarray(BASE) / max(BASE)
    for scene_, off in ((white, lambda e: e < 0.01), (white.replace(objects=(averaged,)), lambda e: e > 0.05)):
        c = linear(renderer.render(scene_, "phong")[48, 30, :3])  # u ≈ 0.33 on the equator: the metal half
        assert off(np.abs(c / c.max() - hue).max()), c


def linear(c):
    """The frame's sRGB-encoded value decoded (glTF scenes render sRGB output)."""
    c = np.asarray(c, float)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


# --- KHR_materials_specular under pbr: a dielectric's f0 = min(f0_ior · specularColorFactor, 1) · specularFactor

SPECULAR = dict(illumination="pbr", base_color=BASE, metallic=0.0, roughness=0.35, specular=0.6,
                specular_color=(1.0, 0.4, 2.0))


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_specular_colour_and_factor_scale_f0_as_the_reference(renderer, shading):
    from checks import compare_with_reference

    s = sphere_scene("mixed", **SPECULAR)
    compare_with_reference(renderer, s, shading, p99=0.006 / 255, rmse=0.0012 / 255, min_covered=3000)
    plain = renderer.render(sphere_scene("mixed", **dict(SPECULAR, specular=1.0, specular_color=(1.0, 1.0, 1.0))),
                            shading)
    assert np.abs(renderer.render(s, shading) - plain).max() > 0.02  # the factors change the picture


def test_a_gltf_files_khr_materials_specular_sets_the_factors(tmp_path):
    from gltf_files import Gltf
    from shadeview import Scene

    g = Gltf()
    mesh = ball()
    prim = g.primitive(mesh.positions, mesh.faces, NORMAL=mesh.vertex_normals)
    prim["material"] = g.material(pbrMetallicRoughness={"metallicFactor": 0.0}, extensions={
        "KHR_materials_specular": {"specularFactor": 0.6, "specularColorFactor": [1.0, 0.4, 2.0]}})
    g.node(mesh=g.mesh(prim))
    g.doc["extensionsUsed"] = ["KHR_materials_specular"]
    s = Scene.from_mesh(g.write_glb(tmp_path / "spec.glb"))
    m = s.material_of(s.objects[0])
    assert (m.illumination, m.specular, m.specular_color) == ("pbr", 0.6, (1.0, 0.4, 2.0))
    from shadeview.model.materials import specular_f0

    np.testing.assert_allclose(specular_f0(m), np.minimum(0.04 * np.array([1.0, 0.4, 2.0]), 1) * 0.6, rtol=1e-12)


def test_a_picture_without_texture_coordinates_is_refused_in_one_line():
    from shadeview import Scene
    from shadeview.core.errors import SceneError

    bare = make_primitive("icosphere", subdivisions=1)
    with pytest.raises(SceneError, match="metallic-roughness picture needs the texture coordinates"):
        Scene(objects=(Object(bare, MATERIAL, material_maps=maps(occlusion=False)),))
    with pytest.raises(SceneError, match="occlusion_strength"):
        Scene(objects=(Object(ball(), MATERIAL, material_maps=dataclasses.replace(maps(), occlusion_strength=2.0)),))
