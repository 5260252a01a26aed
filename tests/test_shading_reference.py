"""Framebuffers of all three shading models against the float64 CPU reference.

Every comparison goes through ``checks.compare_with_reference``: no NaN or Inf
before the clamp, coverage agreeing, facet disagreements excluded and counted,
then p99 and RMSE of the absolute error under bounds set near the measured
error (see tests/checks.py for the figures).
"""

from __future__ import annotations

import numpy as np
import pytest

from checks import compare_with_reference, render_checked
from reference import render_reference
from scenes import LIGHT_SETS, off_origin_scene, sphere_scene


@pytest.mark.parametrize("lights", sorted(LIGHT_SETS))
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_matches_float64_reference(renderer, shading, lights):
    scene = sphere_scene(lights)
    stats, frame, ref = compare_with_reference(renderer, scene, shading, min_covered=3000)
    # The scene must actually exercise the light: not a black or saturated frame.
    assert 0.02 < float(ref[frame.mask].mean()) < 0.98


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_an_object_off_the_origin_under_a_camera_aimed_beside_it(renderer, shading):
    scene = off_origin_scene()
    stats, frame, ref = compare_with_reference(renderer, scene, shading, min_covered=2500)
    assert 0.02 < float(ref[frame.mask].mean()) < 0.98


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_light_behind_the_object_lights_only_its_rim(renderer, shading):
    from shadeview import PointLight

    scene = sphere_scene("ambient").replace(lights=(PointLight((2.4, 0.6, -3.2), 2.0),))
    stats, frame, ref = compare_with_reference(renderer, scene, shading)
    lit = frame.color.max(axis=-1) > 0
    # Only a thin rim faces the light: the specular lobe where N·L <= 0 must stay dark.
    assert 0 < lit[frame.mask].mean() < 0.25, lit[frame.mask].mean()


@pytest.mark.parametrize("lights", ["point", "several_each"])
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_unclamped_output_keeps_values_above_one(renderer, shading, lights):
    from shadeview import AmbientLight, PointLight

    scene = sphere_scene(lights, ka=(1, 1, 1))
    if lights == "point":
        scene = scene.replace(lights=(AmbientLight(0.5), PointLight((2.0, 2.0, 3.0), 3.0, attenuation=(0.5, 0.1, 0.05))))
    else:
        scene = scene.replace(lights=tuple(_scaled(l, 4.0) for l in scene.lights))
    stats, frame, ref = compare_with_reference(renderer, scene, shading, clamp=False)
    assert frame.color.max() > 1.5


def _scaled(light, k):
    import dataclasses

    return dataclasses.replace(light, intensity=tuple(np.broadcast_to(np.asarray(light.intensity, float), 3) * k))


def test_background_and_coverage(renderer):
    scene = sphere_scene("directional")
    scene = scene.replace(render=scene.render.__class__(width=80, height=60, background=(0.1, 0.2, 0.3)))
    frame = renderer.render_frame(scene, "phong", mask=True)
    assert frame.color.shape == (60, 80, 3) and frame.color.dtype == np.float32
    background = frame.color[~frame.mask]
    np.testing.assert_allclose(background, np.broadcast_to([0.1, 0.2, 0.3], background.shape), atol=1e-6)
    _, covered, _, _ = render_reference(scene, "phong")
    assert (frame.mask != covered).mean() <= 0.005


def test_row_zero_is_the_top(renderer):
    # A light from above: the top half of the sphere is brighter than the bottom.
    from shadeview import DirectionalLight

    scene = sphere_scene("ambient").replace(lights=(DirectionalLight((0, -1, 0), 1.0),))
    img = renderer.render(scene, "phong")
    h = img.shape[0]
    assert img[: h // 2].mean() > 3 * img[h // 2 :].mean()


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_srgb_is_not_applied_to_unclamped_output(renderer, shading):
    from shadeview import RenderSettings

    bright = tuple(_scaled(light, 3.0) for light in LIGHT_SETS["mixed"])
    scene = sphere_scene("mixed", ka=(1, 1, 1)).replace(lights=bright)
    linear = render_checked(renderer, scene, shading, clamp=False)
    srgb_scene = scene.replace(render=RenderSettings(width=96, height=96, srgb=True, background=(0.2, 0.3, 1.5)))
    encoded = render_checked(renderer, srgb_scene, shading, clamp=False)
    assert linear.color.max() > 1.5
    np.testing.assert_array_equal(encoded.color[encoded.mask], linear.color[linear.mask])
    np.testing.assert_allclose(encoded.color[~encoded.mask][0], [0.2, 0.3, 1.5], rtol=1e-7)


def test_srgb_output_encodes_the_clamped_linear_value(renderer):
    from shadeview import RenderSettings

    scene = sphere_scene("mixed")
    linear = renderer.render(scene, "phong")
    srgb_scene = scene.replace(render=RenderSettings(width=96, height=96, srgb=True, background=(0.2, 0.2, 0.2)))
    encoded = renderer.render_frame(srgb_scene, "phong", mask=True)
    expected = np.where(linear <= 0.0031308, linear * 12.92, 1.055 * np.power(linear, 1 / 2.4) - 0.055)
    np.testing.assert_allclose(encoded.color[encoded.mask], expected[encoded.mask], atol=2e-5)
    bg = 1.055 * 0.2 ** (1 / 2.4) - 0.055
    np.testing.assert_allclose(encoded.color[~encoded.mask], bg, atol=1e-6)


def test_background_is_clamped_with_the_rest(renderer):
    from shadeview import RenderSettings

    scene = sphere_scene("point").replace(render=RenderSettings(width=40, height=40, background=(3.0, 0.5, 0.0)))
    frame = renderer.render_frame(scene, "flat", mask=True)
    np.testing.assert_allclose(frame.color[~frame.mask][0], [1.0, 0.5, 0.0])
    raw = renderer.render_frame(scene, "flat", mask=True, clamp=False)
    np.testing.assert_allclose(raw.color[~raw.mask][0], [3.0, 0.5, 0.0])


def test_the_default_camera_frames_the_mesh_at_every_aspect(renderer):
    from shadeview import Scene, make_primitive

    scene = Scene.from_mesh(make_primitive("icosphere", subdivisions=3))
    for w, h in ((200, 40), (40, 200), (64, 64)):
        mask = renderer.render_frame(scene.with_overrides(width=w, height=h), "phong", mask=True).mask
        assert mask.any()
        assert not (mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any()), (w, h)


def test_depth_and_normal_buffers(renderer):
    scene = sphere_scene("directional", subdivisions=3)
    for shading in ("phong", "flat"):
        frame = renderer.render_frame(scene, shading, mask=True, depth=True, normal=True)
        _, covered, face, depth = render_reference(scene, shading)
        both = frame.mask & covered
        np.testing.assert_allclose(frame.depth[both], depth[both], rtol=2e-3)
        assert (frame.depth[~frame.mask] == 0).all()
        lengths = np.linalg.norm(frame.normal[frame.mask], axis=-1)
        np.testing.assert_allclose(lengths, 1.0, atol=1e-4)
        if shading == "phong":  # the interpolated, renormalised vertex normal at each pixel
            mesh = scene.mesh
            from reference import camera_rays, raycast

            eye, dirs, _ = camera_rays(scene.camera, 96, 96)
            _, bary, _ = raycast(mesh.positions, mesh.faces, eye, dirs)
            n = np.einsum("hwk,hwkc->hwc", bary, mesh.vertex_normals[mesh.faces[np.maximum(face, 0)]])
            n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
            agree = np.sum(frame.normal * n, axis=-1)[both]
            assert np.percentile(agree, 1) > 0.9999
        if shading == "flat":
            expected = scene.mesh.face_normals[face]
            agree = np.sum(frame.normal * expected, axis=-1)[both]
            assert np.percentile(agree, 1) > 0.9999
