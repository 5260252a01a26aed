"""KHR_materials_pbrSpecularGlossiness under illumination pbr: converted to metallic-roughness per texel
(shadeview/io/loaders/gltf/specgloss.py). The conversion inverts the extension's own forward map (typed
here from the extension's appendix, not imported) exactly where a material is plainly metal or dielectric
and within the measured bounds elsewhere; a spec-gloss file renders as its metal-rough twin in every shading
model; its pictures are read per texel, not as one value a material. Every file is built here."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from gltf_files import Gltf
from scenes import SHADINGS, sphere_scene
from shadeview import AmbientLight, Scene, make_primitive
from shadeview.core.errors import ShadeviewWarning
from shadeview.core.srgb import decode, encode
from shadeview.io.loaders import load_parts
from shadeview.io.loaders.gltf.specgloss import perceived_brightness, to_metal_rough

SG = "KHR_materials_pbrSpecularGlossiness"
# Linear base colours: the extension's gold, a red plastic, a saturated blue
GOLD, PLASTIC, BLUE = (1.0, 0.766, 0.336), (0.7, 0.1, 0.08), (0.05, 0.1, 0.9)
CLAMP = {"wrapS": 33071, "wrapT": 33071}


def forward(base, metallic, roughness):
    """Metallic-roughness to specular-glossiness as the extension's appendix (its examples) converts it:
    specular = lerp(0.04, b, m), diffuse = b·(1 − 0.04)·(1 − m)/(1 − max(specular)), glossiness = 1 − r."""
    base, m = np.asarray(base, float), np.asarray(metallic, float)[..., None]
    specular = 0.04 * (1 - m) + base * m
    one_minus = 1 - specular.max(axis=-1, keepdims=True)
    diffuse = base * ((1 - 0.04) * (1 - m) / np.maximum(one_minus, 1e-6))
    return diffuse, specular, 1 - np.asarray(roughness, float)


def brdf_inputs(base, metallic):
    """What glTF's BRDF reads of a metallic-roughness material: f0 = lerp(0.04, b, m), c_diff = b·(1 − m)."""
    m = np.asarray(metallic, float)[..., None]
    return 0.04 * (1 - m) + base * m, base * (1 - m)


# --- the conversion alone, float64 ---------------------------------------------------------------------------

def test_plain_metals_and_dielectrics_come_back_exactly():
    rng = np.random.default_rng(1)
    base = rng.random((20000, 3))
    metallic = np.repeat([0.0, 1.0], 10000)
    roughness = rng.random(20000)
    # Exact where one metalness fits every channel: a dielectric brighter than 0.1, a metal brighter than 0.5.
    keep = np.where(metallic == 0, perceived_brightness(base) >= 0.1, perceived_brightness(base) >= 0.5)
    b, m, r = to_metal_rough(*forward(base[keep], metallic[keep], roughness[keep]))
    np.testing.assert_allclose(b, base[keep], atol=1e-9)
    np.testing.assert_allclose(m, metallic[keep], atol=1e-9)
    np.testing.assert_allclose(r, roughness[keep], atol=1e-12)
    # The extension's own example: its gold, diffuse black and specular the gold, glossiness 0.9.
    b, m, r = to_metal_rough((0.0, 0.0, 0.0), GOLD, 0.9)
    np.testing.assert_allclose([*b, m, r], [*GOLD, 1.0, 0.1], atol=1e-12)


# Measured over 400,000 materials drawn uniformly from the cube of base colours × metallic × roughness (a
# quarter each pure metal and pure dielectric): f0 off by at most 0.0604 and c_diff by 0.0095. The worst f0 is a
# dark saturated metal, (0, 0, 0.1) at m = 1, whose specular is dimmer than a dielectric's 0.04: it comes back
# as a black dielectric (m off by 1, base colour by 0.093), which looks nearly alike; among materials whose
# specular brightness is at least 0.04, f0 is at most 0.047 off (a saturated blue at m = 0.19) and m 0.77
# (a near-black dielectric, read as metal of base 0.04). Bounds a little above.
F0_BOUND, C_DIFF_BOUND = 0.065, 0.01


def test_any_material_comes_back_within_the_measured_bounds():
    rng = np.random.default_rng(2)
    n = 100000
    base, metallic, roughness = rng.random((n, 3)), rng.random(n), rng.random(n)
    metallic[: n // 4], metallic[n // 4: n // 2] = 0.0, 1.0
    metallic[-3:], base[-3:] = 1.0, [(0.0, 0.0, 0.1), (0.0, 0.1, 0.0), (0.02, 0.02, 0.02)]  # the dark metals
    b, m, r = to_metal_rough(*forward(base, metallic, roughness))
    (f0, c_diff), (f0_back, c_diff_back) = brdf_inputs(base, metallic), brdf_inputs(b, m)
    assert np.abs(f0_back - f0).max() <= F0_BOUND
    assert np.abs(c_diff_back - c_diff).max() <= C_DIFF_BOUND
    np.testing.assert_allclose(r, roughness, atol=1e-12)
    assert np.abs(f0_back - f0).max() > 0.05  # the dark metals are in the draw: the bound is not loose


# --- files -----------------------------------------------------------------------------------------------------

def _ball():
    """An icosphere with texture coordinates projected along z (glTF's v down): the picture's left half
    (u < 0.5) on the sphere's −x side."""
    s = make_primitive("icosphere", subdivisions=3, normals="exact")
    return s, np.c_[(s.positions[:, 0] + 1) / 2, 1 - (s.positions[:, 1] + 1) / 2]


def _eight(values):
    return np.round(np.clip(values, 0, 1) * 255).astype(np.uint8)


def metal_rough_pictures(n=16):
    """(base colour sRGB, metallic-roughness) 8-bit pictures: gold metal on the left half, red plastic on the
    right; roughness rising from 0.2 at the top to 0.8 at the bottom; in the gold half's top quarter a saturated
    blue, part metal (0.3), where the conversion is approximate."""
    base = np.empty((n, n, 3))
    base[:, : n // 2], base[:, n // 2:], base[: n // 4, : n // 2] = GOLD, PLASTIC, BLUE
    mr = np.zeros((n, n, 3))
    mr[:, : n // 2, 2] = 1.0
    mr[: n // 4, : n // 2, 2] = 0.3
    mr[:, :, 1] = np.linspace(0.2, 0.8, n)[:, None]
    return _eight(encode(base)), _eight(mr)


def spec_gloss_pictures(base8, mr8):
    """The twin's pictures, converted texel by texel with ``forward``: (diffuse sRGB, specular sRGB with the
    glossiness as A)."""
    diffuse, specular, gloss = forward(decode(base8 / 255.0), mr8[..., 2] / 255.0, mr8[..., 1] / 255.0)
    return _eight(encode(diffuse)), np.dstack([_eight(encode(specular)), _eight(gloss)])


def _file(path, material_of, used=()):
    """A glTF of ``_ball`` whose material ``material_of(g)`` makes (it adds its pictures to ``g``)."""
    s, uv = _ball()
    g = Gltf()
    prim = g.primitive(s.positions, s.faces, NORMAL=s.vertex_normals, TEXCOORD_0=uv, TEXCOORD_1=uv[:, ::-1])
    prim["material"] = g.material(**material_of(g))
    g.node(mesh=g.mesh(prim))
    if used:
        g.doc["extensionsUsed"] = list(used)
    return g.write_glb(path)


def twin_files(tmp_path):
    base8, mr8 = metal_rough_pictures()
    diffuse8, sg8 = spec_gloss_pictures(base8, mr8)
    mr = _file(tmp_path / "mr.glb", lambda g: {"pbrMetallicRoughness": {
        "baseColorTexture": {"index": g.picture(base8, sampler=CLAMP)},
        "metallicRoughnessTexture": {"index": g.picture(mr8, sampler=CLAMP)}}})
    sg = _file(tmp_path / "sg.glb", lambda g: {"extensions": {SG: {
        "diffuseTexture": {"index": g.picture(diffuse8, sampler=CLAMP)},
        "specularGlossinessTexture": {"index": g.picture(sg8, sampler=CLAMP)}}}}, used=[SG])
    return mr, sg


def _scene(path, lights="mixed"):
    base = sphere_scene(lights)
    return Scene.from_mesh(path).replace(lights=base.lights, camera=base.camera, render=base.render)


# Measured (llvmpipe, 96 × 96, mixed lights, sRGB output), in each shading model: the frames are equal on the
# gold and the plastic (both convert back exactly, to the 8-bit code) and differ by at most 3.12/255 on the
# blue part metal (its metallic comes back 0.275 for 0.3), on 571 of the 4,704 covered pixels.
TWIN_BOUND, TWIN_SHARE = 4.0 / 255, 0.15  # the largest difference; the share of pixels more than 0.5/255 off


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_spec_gloss_file_renders_as_its_metal_rough_twin(tmp_path, renderer, shading):
    mr, sg = twin_files(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ShadeviewWarning)  # implemented, the pictures aligned: no warning
        scene = _scene(sg)
    m = scene.material_of(scene.objects[0])
    assert (m.illumination, m.base_color, m.metallic, m.roughness) == ("pbr", (1.0, 1.0, 1.0), 1.0, 1.0)
    twin = renderer.render(_scene(mr), shading)[..., :3]
    frame = renderer.render(scene, shading)[..., :3]
    covered = twin.max(axis=-1) > 0
    assert covered.sum() >= 3000
    off = np.abs(frame - twin).max(axis=-1)
    assert off.max() <= TWIN_BOUND, off.max() * 255
    assert (off[covered] > 0.5 / 255).mean() <= TWIN_SHARE, (off[covered] > 0.5 / 255).mean()


def test_the_metal_half_is_read_per_texel(tmp_path, renderer):
    # Under a white ambient light (Phong) a metal shows its base colour's hue, the plastic its own: a picture
    # averaged into one value a material shows one colour on both halves, a specular picture left unread (the
    # factor's white specular everywhere) a white metal, the old classic-only mapping (black diffuse) a black
    # one. The pixels: u ≈ 0.33 and u ≈ 0.67 on the equator.
    _, sg = twin_files(tmp_path)
    frame = renderer.render(_scene(sg).replace(lights=(AmbientLight(1.0),)), "phong")
    metal, plastic = decode(frame[48, 30, :3] / 1.0), decode(frame[48, 66, :3] / 1.0)
    assert metal.max() > 0.2, metal  # not black
    gold, red = np.asarray(GOLD) / max(GOLD), np.asarray(PLASTIC) / max(PLASTIC)
    assert np.abs(metal / metal.max() - gold).max() < 0.05, metal
    assert np.abs(plastic / plastic.max() - red).max() < 0.1, plastic
    assert np.abs(metal / metal.max() - plastic / plastic.max()).max() > 0.3


def test_phong_reads_the_diffuse_picture_and_pbr_the_converted_one(tmp_path):
    _, sg = twin_files(tmp_path)
    base8, mr8 = metal_rough_pictures()
    diffuse8, _ = spec_gloss_pictures(base8, mr8)
    pbr = _scene(sg)
    phong = pbr.with_illumination("phong")
    np.testing.assert_array_equal(phong.objects[0].texture.image, diffuse8)
    np.testing.assert_allclose(phong.material_of(phong.objects[0]).kd, 1.0)  # diffuseFactor, as before
    # The converted pictures are the twin's but in the blue quarter (measured there: base colour 3 codes off,
    # metallic 6).
    converted = pbr.objects[0]
    off = [np.abs(converted.texture.image.astype(int) - base8).max(axis=-1),
           np.abs(converted.material_maps.metallic_roughness.image[..., 1:].astype(int) - mr8[..., 1:]).max(axis=-1)]
    for o in off:
        assert o[4:].max() == 0 and o[:, 8:].max() == 0 and o.max() <= 8, o
    assert pbr.replace().objects[0].texture is converted.texture  # the viewer's key and back
    assert phong.with_illumination("pbr").objects[0].texture is converted.texture


def test_factors_alone_convert_and_differing_pictures_resample(tmp_path):
    (part,) = load_parts(_file(tmp_path / "gold.glb", lambda g: {"extensions": {SG: {
        "diffuseFactor": [0.0, 0.0, 0.0, 1.0], "specularFactor": list(GOLD), "glossinessFactor": 0.9}}}))
    m = part.material
    np.testing.assert_allclose([*m.base_color, m.metallic, m.roughness], [*GOLD, 1.0, 0.1], atol=1e-12)
    assert part.material_maps is None and part.texture is None
    # A 4 × 4 diffuse picture beside an 8 × 8 specular one: both at 8 × 8.
    (part,) = load_parts(_file(tmp_path / "sizes.glb", lambda g: {"extensions": {SG: {
        "diffuseTexture": {"index": g.picture((200, 60, 40), size=(4, 4))},
        "specularGlossinessTexture": {"index": g.picture((10, 10, 10), size=(8, 8))}}}}))
    assert part.texture.image.shape == (8, 8, 3) and part.material_maps.metallic_roughness.image.shape == (8, 8, 3)


def test_a_specular_picture_on_other_uvs_is_read_as_its_mean_with_a_warning(tmp_path):
    left = np.zeros((8, 8, 4), np.uint8)
    left[:, :4] = (255, 196, 86, 230)  # gold metal, glossiness 0.9, on the left; black and rough on the right
    path = _file(tmp_path / "uv1.glb", lambda g: {"extensions": {SG: {
        "diffuseTexture": {"index": g.picture((30, 30, 30))},
        "specularGlossinessTexture": {"index": g.picture(left), "texCoord": 1}}}})
    with pytest.warns(ShadeviewWarning, match="other texture coordinates") as caught:
        (part,) = load_parts(path)
    assert len([w for w in caught if "other texture coordinates" in str(w.message)]) == 1
    mr = part.material_maps.metallic_roughness.image
    assert (mr == mr[0, 0]).all()  # one value: the picture's mean
    mean = decode(left[..., :3] / 255.0).reshape(-1, 3).mean(axis=0)
    _, metallic, roughness = to_metal_rough(decode(30 / 255.0) * np.ones(3), mean, (left[..., 3] / 255.0).mean())
    assert abs(int(mr[0, 0, 2]) - round(float(metallic) * 255)) <= 1
    assert abs(int(mr[0, 0, 1]) - round(float(roughness) * 255)) <= 1
