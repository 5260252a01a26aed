"""Thin glass (KHR_materials_transmission and KHR_materials_volume under illumination pbr, docs/shading.md
"Glass"): a transmissive sphere over a coloured square, both in a glTF file the test writes, against the float64
reference (which composites c·a + behind·(1 − a + a·t·c_diff·T) as the blender does); a volume's tint; and
transmission 0 drawing as the opaque material, byte for byte."""

from __future__ import annotations

import numpy as np
import pytest

from checks import compare_with_reference
from gltf_files import SQUARE, SQUARE_FACES, Gltf
from scenes import LIGHT_SETS, SHADINGS

from shadeview import Camera, RenderSettings, Scene, make_primitive
from shadeview.core.errors import ShadeviewWarning
from shadeview.io.loaders import load_parts
from shadeview.io.loaders.gltf.extensions import EXTENSIONS
from shadeview.model.materials import Material, transmits, volume_tint

# Measured on EGL (llvmpipe), 2026-12-22, worst of the six cases (clear and tinted, three shading models):
# p99 0.00076/255 and RMSE 0.00014/255 (the tinted Gouraud ball); the bounds are about twice that.
GLASS_P99 = 0.0016 / 255
GLASS_RMSE = 0.0003 / 255

CAMERA = Camera(eye=(0.2, 0.3, 4.0), target=(0.0, 0.0, 0.0), fov=40)
VOLUME = {"attenuationColor": [0.9, 0.5, 0.2], "attenuationDistance": 0.5, "thicknessFactor": 1.0}


def glass_file(path, transmission=0.7, volume=None, extensions=True, red=None):
    """A pbr sphere of radius 0.8 (transmission ``transmission``, ``volume`` its KHR_materials_volume) in front of
    an opaque green-blue square at z = −1.5, seen by CAMERA."""
    g = Gltf()
    ball = make_primitive("icosphere", subdivisions=3, normals="exact")
    glass = {"pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.8, 0.6, 1.0], "metallicFactor": 0.0,
                                      "roughnessFactor": 0.3}}
    if extensions:
        glass["extensions"] = {"KHR_materials_transmission": {"transmissionFactor": transmission}}
        if red is not None:  # a transmissionTexture: t in its red channel, rows of two values
            texels = np.zeros((2, 2, 3), np.uint8)
            texels[..., 0] = np.asarray(red, np.uint8).reshape(2, 2)
            glass["extensions"]["KHR_materials_transmission"]["transmissionTexture"] = {"index": g.picture(texels)}
        if volume is not None:
            glass["extensions"]["KHR_materials_volume"] = volume
        g.doc["extensionsUsed"] = ["KHR_materials_transmission"] + (["KHR_materials_volume"] if volume else [])
    g.material(**glass)
    g.material(pbrMetallicRoughness={"baseColorFactor": [0.2, 0.7, 0.5, 1.0], "metallicFactor": 0.0,
                                     "roughnessFactor": 0.8})
    square = (SQUARE - [0.5, 0.5, 0.0]) * 3.0 + [0.0, 0.0, -1.5]
    g.node(mesh=g.mesh({**g.primitive(square, SQUARE_FACES, NORMAL=np.tile([0.0, 0.0, 1.0], (4, 1))), "material": 1}))
    g.node(mesh=g.mesh({**g.primitive(ball.positions * 0.8, ball.faces, NORMAL=ball.vertex_normals), "material": 0}))
    return g.write_gltf(path)


def _scene(path):
    return Scene.from_mesh(path).replace(lights=LIGHT_SETS["mixed"], camera=CAMERA,
                                         render=RenderSettings(width=96, height=96))


def test_the_glass_keys_come_from_the_file_with_one_warning(tmp_path):
    with pytest.warns(ShadeviewWarning, match="no refraction and no rough transmission") as seen:
        ball = load_parts(glass_file(tmp_path / "g.gltf", 0.7, VOLUME))[1]
    assert sum("no refraction" in str(w.message) for w in seen) == 1
    m = ball.material
    assert (m.illumination, m.transmission, m.attenuation_color, m.attenuation_distance, m.thickness) == \
        ("pbr", 0.7, (0.9, 0.5, 0.2), 0.5, 1.0)
    assert volume_tint(m) == pytest.approx((0.81, 0.25, 0.04))  # attenuation_color^(1/0.5)
    for name in ("KHR_materials_transmission", "KHR_materials_volume"):
        assert EXTENSIONS[name][0] == "implemented" and "no refraction" in EXTENSIONS[name][2]


def test_the_transmission_texture_is_not_averaged_into_the_factor(tmp_path):
    # It is read per texel where the model evaluates (tests/test_glass_pictures.py), no longer one mean a
    # material; this sphere has no TEXCOORD_0, so the picture has nowhere to be read and the factor stands alone.
    with pytest.warns(ShadeviewWarning):
        ball = load_parts(glass_file(tmp_path / "g.gltf", 0.8, red=[255, 255, 0, 102]))[1]
    assert ball.material.transmission == 0.8 and ball.material_maps is None


def test_scene_files_read_the_glass_keys_and_phong_refuses_them(tmp_path):
    from test_illumination import _scene_file

    from shadeview.model.schema import Invalid

    m = Scene.load(_scene_file(tmp_path, 'illumination = "pbr"\ntransmission = 0.4\nattenuation_color = [1, 0.5, 0.25]\n'
                                         'attenuation_distance = 2.0\nthickness = 1.0')).material
    assert (m.transmission, m.attenuation_color, m.attenuation_distance, m.thickness) == (0.4, (1.0, 0.5, 0.25), 2.0, 1.0)
    assert volume_tint(m) == pytest.approx((1.0, 0.5 ** 0.5, 0.5))
    with pytest.raises((Invalid, Exception), match="material.transmission: not read by illumination"):
        Scene.load(_scene_file(tmp_path, 'illumination = "phong"\ntransmission = 0.4'))
    for bad, what in (("transmission = 1.5", "transmission"), ("thickness = -1", "thickness"),
                      ("attenuation_distance = -2", "attenuation_distance")):
        with pytest.raises(Exception, match=f"material.{what}"):
            Scene.load(_scene_file(tmp_path, 'illumination = "pbr"\n' + bad))


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_glass_sphere_shows_the_square_behind_as_the_reference_does(tmp_path, renderer, shading):
    with pytest.warns(ShadeviewWarning):
        scene = _scene(glass_file(tmp_path / "g.gltf", 0.7))
    _, frame, ref = compare_with_reference(renderer, scene, shading, p99=GLASS_P99, rmse=GLASS_RMSE,
                                           min_covered=3000)
    solid = renderer.render(_scene(glass_file(tmp_path / "s.gltf", extensions=False)), shading)
    # the ball's centre: the square behind shows through the glass, so the picture differs from the solid ball's
    # by far more than the bounds, and is greener (the square's colour through the warm glass)
    centre = (slice(40, 56), slice(40, 56))
    seen, opaque = np.asarray(frame.color)[centre], np.asarray(solid, float)[centre]
    assert np.abs(seen - opaque).mean() > 0.05
    assert (seen[..., 1] - seen[..., 0]).mean() > (opaque[..., 1] - opaque[..., 0]).mean() + 0.02


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_volume_tints_what_the_glass_lets_through(tmp_path, renderer, shading):
    with pytest.warns(ShadeviewWarning):
        clear = _scene(glass_file(tmp_path / "c.gltf", 0.9))
        tinted = _scene(glass_file(tmp_path / "t.gltf", 0.9, VOLUME))
    compare_with_reference(renderer, tinted, shading, p99=GLASS_P99, rmse=GLASS_RMSE, min_covered=3000)
    a = renderer.render_frame(clear, shading).color[40:56, 40:56]
    b = renderer.render_frame(tinted, shading).color[40:56, 40:56]
    # T = (0.81, 0.25, 0.04): blue keeps least, red most, of what it showed through clear glass
    kept = b.mean(axis=(0, 1)) / a.mean(axis=(0, 1))
    assert kept[2] < kept[1] < kept[0] and kept[1] < 0.8


@pytest.mark.parametrize("shading", SHADINGS)
def test_transmission_0_is_the_opaque_material_byte_for_byte(tmp_path, renderer, shading):
    zero = _scene(glass_file(tmp_path / "z.gltf", 0.0))
    solid = _scene(glass_file(tmp_path / "s.gltf", extensions=False))
    assert zero.objects[1].material.transmission == 0.0
    np.testing.assert_array_equal(renderer.render(zero, shading), renderer.render(solid, shading))


def test_glass_without_pbr_is_opaque():
    m = Material(illumination="phong", transmission=0.5)
    assert not transmits(m) and transmits(Material(illumination="pbr", transmission=0.5))
