"""The classic mapping of glTF's metallic-roughness (illumination phong and blinn on a glTF file) per texel:
kd = b·(1 − m), ks = 0.04·(1 − m) + b·m and n from r² at each texel where the shading model evaluates (per
pixel in Phong, per vertex in Gouraud, at the facet's centroid in flat), the occlusion picture dimming ka·Ia
alone, against the float64 reference (tests/reference.py's ``_classic_texel``) on a half-metal sphere; a glTF
file under ``--illumination phong`` reads its picture per texel, not its mean; and the pixel inspector's panel
is the rendered pixel."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from scenes import SHADINGS
from shadeview import Material
from test_material_maps import BASE, _file_scene, _gltf_ball, compare_inside, scene

# Measured (llvmpipe, 96 × 96, inside the silhouette's margin): p99 0.00013/255, RMSE 0.00003/255, the worst
# Phong under the mixed lights.
BOUNDS = (0.0003 / 255, 0.00007 / 255)  # p99, RMSE


def classic(model="phong"):
    # ka = b as the loader's mapping gives; kd, ks and n are the shader's per texel, these never read
    return Material(illumination=model, base_color=BASE, metallic=1.0, roughness=0.9, ka=BASE, kd=(0.3, 0.3, 0.3),
                    ks=(0.5, 0.5, 0.5), shininess=7.0)


# Blinn's lobe at the picture's rough texels (n near 1) does not vanish at the terminator: (N·H)^n is large
# where N·L crosses 0, so a facet whose centroid sees a light at N·L ≈ ±1e-7 is lit in float32 and not in
# float64 (measured: 2 facets of flat's, 19/255, under the spot light), which is Blinn–Phong's own step, not
# the mapping's; Gouraud and Phong smooth it away. So flat is checked under phong's lobe only.
CASES = [(shading, model) for shading in SHADINGS for model in ("phong", "blinn") if (shading, model) != ("flat", "blinn")]


@pytest.mark.parametrize("lights,colored", [("ambient", False), ("mixed", False), ("mixed", True)])
@pytest.mark.parametrize("shading,model", CASES)
def test_a_half_metal_picture_under_the_classic_mapping_matches_the_reference(renderer, shading, model, lights,
                                                                               colored):
    stats = compare_inside(renderer, scene(lights, material=classic(model), colored=colored), shading)
    assert stats["p99"] <= BOUNDS[0] and stats["rmse"] <= BOUNDS[1], stats


def test_a_gltf_file_under_phong_reads_its_picture_per_texel(tmp_path, renderer):
    s = _file_scene(_gltf_ball(tmp_path), "mixed").with_illumination("phong")
    obj = s.objects[0]
    assert s.material_of(obj).illumination == "phong" and obj.material_maps.metallic_roughness is not None
    for shading in SHADINGS:
        stats = compare_inside(renderer, s, shading)
        assert stats["p99"] <= BOUNDS[0] and stats["rmse"] <= BOUNDS[1], (shading, stats)
    # The reference reads the picture per texel, so the bounds above hold only if the shader does; the
    # loader's one mapped kd, ks and n a material (the picture's mean) is another picture (measured 0.3 off).
    averaged = s.replace(objects=(dataclasses.replace(obj, material_maps=None),))
    assert np.abs(renderer.render(averaged, "phong") - renderer.render(s, "phong")).max() > 0.1


@pytest.mark.parametrize("shading", SHADINGS)
def test_the_panel_under_the_classic_mapping_is_the_rendered_pixel(renderer, shading):
    from shadeview.lesson.explain import explain, lines
    from test_explain_texels import _inside

    s = scene("mixed", material=classic())
    frame = renderer.render_frame(s, shading, face=True, mask=True)
    ys, xs = np.nonzero(_inside(frame.face >= 0))
    errors = []
    for k in np.random.default_rng(7).choice(len(xs), size=20, replace=False):
        x, y = int(xs[k]), int(ys[k])
        e = explain(s, renderer.surface_at(s, x, y, shading), shading)
        errors.append(float(np.abs(e.shown.output - frame.color[y, x]).max()))
        assert "so kd (" in "\n".join(lines(e))
    # measured worst 0.0003/255
    assert max(errors) <= 0.001 / 255, np.max(errors) * 255
