"""Framebuffers of all three shading models against the float64 CPU reference.

Tolerance: on pixels covered in both images, the 99th percentile of the
absolute error is at most 2/255 and the RMSE at most 1/255 (float32 GPU
arithmetic against float64; edge pixels where the rasteriser and the ray cast
pick different triangles are the outliers the percentile allows).
"""

from __future__ import annotations

import numpy as np
import pytest

from reference import error_stats, render_reference
from scenes import LIGHT_SETS, sphere_scene

P99_TOL = 2 / 255
RMSE_TOL = 1 / 255


def _compare(renderer, scene, shading, clamp=True):
    frame = renderer.render_frame(scene, shading, clamp=clamp, mask=True)
    ref, covered, _, _ = render_reference(scene, shading, clamp=clamp)
    both = frame.mask & covered
    assert both.sum() > 0.3 * covered.size, "the mesh should cover a good part of the frame"
    # Coverage may differ only along the silhouette.
    assert (frame.mask != covered).mean() < 0.02
    return error_stats(frame.color, ref, both), frame, ref


@pytest.mark.parametrize("lights", sorted(LIGHT_SETS))
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_matches_float64_reference(renderer, shading, lights):
    scene = sphere_scene(lights)
    stats, frame, ref = _compare(renderer, scene, shading)
    assert stats["p99"] <= P99_TOL, stats
    assert stats["rmse"] <= RMSE_TOL, stats
    # The scene must actually exercise the light: not a black or saturated frame.
    assert 0.02 < float(ref[frame.mask].mean()) < 0.98


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_unclamped_output_keeps_values_above_one(renderer, shading):
    from shadeview import AmbientLight, PointLight

    scene = sphere_scene("point", ka=(1, 1, 1))
    scene = scene.replace(lights=(AmbientLight(0.5), PointLight((2.0, 2.0, 3.0), 3.0, attenuation=(0.5, 0.1, 0.05))))
    stats, frame, ref = _compare(renderer, scene, shading, clamp=False)
    assert frame.color.max() > 1.5
    assert stats["p99"] <= 2 * P99_TOL * max(1.0, float(ref.max())), stats


def test_background_and_coverage(renderer):
    scene = sphere_scene("directional")
    scene = scene.replace(render=scene.render.__class__(width=80, height=60, background=(0.1, 0.2, 0.3)))
    frame = renderer.render_frame(scene, "phong", mask=True)
    assert frame.color.shape == (60, 80, 3) and frame.color.dtype == np.float32
    np.testing.assert_allclose(frame.color[~frame.mask], np.broadcast_to([0.1, 0.2, 0.3], frame.color[~frame.mask].shape), atol=1e-6)
    _, covered, _, _ = render_reference(scene, "phong")
    assert (frame.mask != covered).mean() < 0.02


def test_row_zero_is_the_top(renderer):
    # A light from above: the top half of the sphere is brighter than the bottom.
    from shadeview import DirectionalLight

    scene = sphere_scene("ambient").replace(lights=(DirectionalLight((0, -1, 0), 1.0),))
    img = renderer.render(scene, "phong")
    h = img.shape[0]
    assert img[: h // 2].mean() > 3 * img[h // 2 :].mean()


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
