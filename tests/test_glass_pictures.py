"""Thin glass's pictures read per texel under illumination pbr (material_maps_pars.glsl, transmission_frag.glsl):
KHR_materials_volume's thicknessTexture (G: T = attenuationColor^(thicknessFactor·G/attenuationDistance)) and
KHR_materials_transmission's transmissionTexture (R: t = transmissionFactor·R), read where the shading model
evaluates (per pixel in Phong, per vertex in Gouraud, at each facet's centroid in flat). A glass quad, in a glTF file
the test writes, whose picture is 0 on its left half and 1 on its right, over a coloured square: each half shows
what the same glass without the picture shows at 0 and at 1, and the whole matches the float64 reference
(tests/reference.py's ``texel_material`` and ``_glass_texels``); a thickness picture on the second texture
coordinates reads them.

Bounds are about twice the largest error measured: see P99 and RMSE."""

from __future__ import annotations

import numpy as np
import pytest

from checks import compare_with_reference
from gltf_files import SQUARE, SQUARE_FACES, Gltf
from scenes import LIGHT_SETS, SHADINGS

from shadeview import Camera, RenderSettings, Scene
from shadeview.core.errors import ShadeviewWarning

# Measured on EGL (llvmpipe), 2026-12-22, worst of 21 cases (a thickness picture, one on the second set, a
# transmission picture, both with and without vertex colours, and the tinted and clear glass without one; three
# models each): p99 0.00009/255 (the
# second set, Phong), RMSE 0.00002/255, max 0.0003/255 (float32's rounding: the quad is flat, so even Gouraud's
# interpolated sums are the reference's); the bounds are about twice that.
P99 = 0.0002 / 255
RMSE = 0.00005 / 255

# off the axis by a fraction of a pixel, so no pixel centre falls on the grid's edges and diagonals
CAMERA = Camera(eye=(0.0131, 0.0077, 4.0), target=(0.0131, 0.0077, 0.0), fov=40)
VOLUME = {"attenuationColor": [0.9, 0.5, 0.2], "attenuationDistance": 0.5, "thicknessFactor": 1.0}
CELLS = 12  # the quad's grid: Gouraud and flat read the picture at its vertices and facet centroids
# Columns of the 96 × 96 frame well inside each half of the quad (x from about −0.9 to 0.9 on the screen), away
# from the middle, where Gouraud's and flat's cells straddle the picture's edge, and from the rim.
LEFT, RIGHT = (slice(30, 66), slice(22, 42)), (slice(30, 66), slice(54, 74))


def half_picture(channel: int) -> np.ndarray:
    """16 × 16 texels whose ``channel`` is 0 on the left half (u < 0.5) and 255 on the right; the other two
    channels the reverse, so a picture read in the wrong channel shows it."""
    img = np.zeros((16, 16, 3), np.uint8)
    img[:, :8] = 255
    img[:, :8, channel] = 0
    img[:, 8:, channel] = 255
    img[:, 8:, [c for c in range(3) if c != channel]] = 0
    return img


def grid(n=CELLS):
    """A unit square in z = 0 of n × n cells (two triangles each), x and y in [−0.9, 0.9], glTF's uv (v down)."""
    s = np.linspace(0.0, 1.0, n + 1)
    u, v = np.meshgrid(s, s)
    positions = np.c_[(u.ravel() - 0.5) * 1.8, (v.ravel() - 0.5) * 1.8, np.zeros(u.size)]
    uv = np.c_[u.ravel(), 1.0 - v.ravel()]
    i = (np.arange(n)[None, :] + (n + 1) * np.arange(n)[:, None]).ravel()
    faces = np.concatenate([np.c_[i, i + 1, i + n + 2], np.c_[i, i + n + 2, i + n + 1]])
    return positions, faces, uv


def glass_quad(path, *, transmission=0.9, volume=None, thickness_picture=False, transmission_picture=False,
               second_set=False, colored=False):
    """A glass quad (pbr, transmission ``transmission``, ``volume`` its KHR_materials_volume) in front of an
    opaque blue-grey square at z = −1.5; the pictures, where asked, split as ``half_picture``. ``second_set``:
    the thickness picture reads TEXCOORD_1, the first set mirrored (u → 1 − u), and a transmission picture of
    R = 1 everywhere reads TEXCOORD_0, so the mesh carries both sets. ``colored``: with vertex colours (COLOR_0),
    so a surface colour combines the sums per pixel, t travelling from the vertex stage beside them in flat and
    Gouraud (lit_frag.glsl) where without one the vertex stage combines them."""
    g = Gltf()
    clamp = {"wrapS": 33071, "wrapT": 33071}  # no wrap across the picture's edges
    glass = {"KHR_materials_transmission": {"transmissionFactor": transmission}}
    if transmission_picture or second_set:
        picture = g.picture((255, 0, 0)) if second_set else g.picture(half_picture(0), sampler=clamp)
        glass["KHR_materials_transmission"]["transmissionTexture"] = {"index": picture}
    if volume is not None:
        glass["KHR_materials_volume"] = dict(volume)
        if thickness_picture:
            glass["KHR_materials_volume"]["thicknessTexture"] = {"index": g.picture(half_picture(1), sampler=clamp),
                                                                 **({"texCoord": 1} if second_set else {})}
    g.doc["extensionsUsed"] = list(glass)
    g.material(pbrMetallicRoughness={"baseColorFactor": [0.95, 0.9, 0.85, 1.0], "metallicFactor": 0.0,
                                     "roughnessFactor": 0.4}, extensions=glass)
    g.material(pbrMetallicRoughness={"baseColorFactor": [0.25, 0.4, 0.5, 1.0], "metallicFactor": 0.0,
                                     "roughnessFactor": 0.8})
    square = (SQUARE - [0.5, 0.5, 0.0]) * 3.0 + [0.0, 0.0, -1.5]
    g.node(mesh=g.mesh({**g.primitive(square, SQUARE_FACES, NORMAL=np.tile([0.0, 0.0, 1.0], (4, 1))), "material": 1}))
    positions, faces, uv = grid()
    sets = {"TEXCOORD_0": uv, **({"TEXCOORD_1": np.c_[1.0 - uv[:, 0], uv[:, 1]]} if second_set else {})}
    if colored:
        sets["COLOR_0"] = np.c_[0.7 + 0.3 * uv[:, 1], np.full(len(uv), 0.9), 1.0 - 0.3 * uv[:, 0]]
    g.node(mesh=g.mesh({**g.primitive(positions, faces, NORMAL=np.tile([0.0, 0.0, 1.0], (len(positions), 1)),
                                      **sets), "material": 0}))
    return g.write_gltf(path)


def scene_of(path):
    with pytest.warns(ShadeviewWarning, match="thin glass"):
        return Scene.from_mesh(path).replace(lights=LIGHT_SETS["mixed"], camera=CAMERA,
                                             render=RenderSettings(width=96, height=96))


def halves(renderer, scene, shading):
    c = np.asarray(renderer.render_frame(scene, shading).color, float)
    return c[LEFT], c[RIGHT]


def test_a_files_glass_pictures_reach_the_object_and_the_factors_stay_whole(tmp_path):
    s = scene_of(glass_quad(tmp_path / "q.gltf", transmission=0.8, volume=VOLUME, thickness_picture=True,
                            transmission_picture=True))
    quad = s.objects[1]
    m = s.material_of(quad)
    # the factors alone: the transmission picture's mean is no longer folded into the material
    assert (m.transmission, m.thickness, m.attenuation_distance) == (0.8, 1.0, 0.5)
    np.testing.assert_array_equal(quad.material_maps.thickness.image, half_picture(1))
    np.testing.assert_array_equal(quad.material_maps.transmission.image, half_picture(0))
    assert quad.material_maps.metallic_roughness is None and quad.material_maps.occlusion is None


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_thickness_picture_tints_only_where_it_is_thick(tmp_path, renderer, shading):
    pictured = scene_of(glass_quad(tmp_path / "p.gltf", volume=VOLUME, thickness_picture=True))
    compare_with_reference(renderer, pictured, shading, p99=P99, rmse=RMSE, min_covered=4000)
    clear = scene_of(glass_quad(tmp_path / "c.gltf"))
    tinted = scene_of(glass_quad(tmp_path / "t.gltf", volume=VOLUME))
    (left, right), (clear_left, _), (_, tinted_right) = (halves(renderer, x, shading) for x in (pictured, clear, tinted))
    # thickness 0 on the left: clear glass; 1 on the right: the volume's whole tint, T = (0.81, 0.25, 0.04)
    assert np.abs(left - clear_left).max() <= 1.5 / 255
    assert np.abs(right - tinted_right).max() <= 1.5 / 255
    assert (left.mean(axis=(0, 1)) - right.mean(axis=(0, 1)))[2] > 0.1


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_transmission_picture_lets_through_only_where_it_is_bright(tmp_path, renderer, shading):
    pictured = scene_of(glass_quad(tmp_path / "p.gltf", transmission_picture=True))
    compare_with_reference(renderer, pictured, shading, p99=P99, rmse=RMSE, min_covered=4000)
    both = scene_of(glass_quad(tmp_path / "b.gltf", volume=VOLUME, transmission_picture=True, thickness_picture=True,
                               colored=True))
    compare_with_reference(renderer, both, shading, p99=P99, rmse=RMSE, min_covered=4000)
    # t = 0.9·R: 0 on the left, where the glass is its opaque material; 0.9 on the right, the whole factor
    nearly_opaque = scene_of(glass_quad(tmp_path / "o.gltf", transmission=1e-6))
    glass = scene_of(glass_quad(tmp_path / "g.gltf"))
    (left, right), (opaque_left, _), (_, glass_right) = (halves(renderer, x, shading)
                                                        for x in (pictured, nearly_opaque, glass))
    assert np.abs(left - opaque_left).max() <= 1.5 / 255
    assert np.abs(right - glass_right).max() <= 1.5 / 255
    assert np.abs(left.mean(axis=(0, 1)) - right.mean(axis=(0, 1))).max() > 0.1


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_thickness_picture_on_the_second_texture_coordinates_reads_them(tmp_path, renderer, shading):
    s = scene_of(glass_quad(tmp_path / "p.gltf", volume=VOLUME, thickness_picture=True, second_set=True))
    assert s.objects[1].material_maps.thickness.uv_set == 1 and s.objects[1].material_maps.transmission.uv_set == 0
    compare_with_reference(renderer, s, shading, p99=P99, rmse=RMSE, min_covered=4000)
    left, right = halves(renderer, s, shading)
    # the second set is the first mirrored: thick, and tinted, on the left
    assert (right.mean(axis=(0, 1)) - left.mean(axis=(0, 1)))[2] > 0.1
