"""explain (the pixel inspector's panel) reads glTF's metallic-roughness and occlusion pictures where each
shading model reads them (flat at the facet centroid, Gouraud at each corner, Phong at the point), so its sum
is the rendered pixel on a sphere whose picture is half metal, half dielectric, and says which texel it used."""

from __future__ import annotations

import numpy as np
import pytest

from scenes import SHADINGS
from test_material_maps import scene as half_metal_scene


def _inside(mask, margin=4):
    inside = mask.copy()
    for _ in range(margin):  # off the silhouette, where Phong's texture() reads a coarser mip level
        inside[1:-1, 1:-1] &= inside[:-2, 1:-1] & inside[2:, 1:-1] & inside[1:-1, :-2] & inside[1:-1, 2:]
    return inside


@pytest.mark.parametrize("lights", ["ambient", "mixed"])
@pytest.mark.parametrize("shading", SHADINGS)
def test_the_panel_reads_the_material_pictures_and_is_the_rendered_pixel(renderer, shading, lights):
    from shadeview.lesson.explain import explain, lines

    scene = half_metal_scene(lights)
    frame = renderer.render_frame(scene, shading, face=True, mask=True)
    ys, xs = np.nonzero(_inside(frame.face >= 0))
    rng = np.random.default_rng(5)
    errors, metals = [], []
    for k in rng.choice(len(xs), size=24, replace=False):
        x, y = int(xs[k]), int(ys[k])
        e = explain(scene, renderer.surface_at(scene, x, y, shading), shading)
        errors.append(float(np.abs(e.shown.output - frame.color[y, x]).max()))
        text = "\n".join(lines(e))
        assert "material pictures at" in text and "metallic-roughness texel" in text
        assert ("occlusion" in text) and ("factors" in text)
        metals.append("metallic (1.0000" in text or "metallic (0.0000" in text)
    # measured worst 0.00038/255 (Phong, mixed lights), 0.00003/255 to 0.00028/255 in the others (llvmpipe)
    assert max(errors) <= 0.001 / 255, np.max(errors) * 255
    assert any(metals)
