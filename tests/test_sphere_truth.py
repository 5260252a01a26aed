"""The icosphere against the exact analytic sphere (ray-cast, analytic normals).

On pixels covered by both, the error falls as the subdivision rises, and at
equal subdivision flat > Gouraud > Phong: the course's claim, measured.
"""

from __future__ import annotations


from reference import error_stats, sphere_truth
from scenes import sphere_scene


def test_error_falls_with_subdivision_and_orders_the_models(egl_renderer):
    rmse = {}
    for sub in (1, 2, 3, 4):
        scene = sphere_scene("mixed", subdivisions=sub, size=(128, 128), shininess=48)
        truth, covered = sphere_truth(scene)
        for shading in ("flat", "gouraud", "phong"):
            frame = egl_renderer.render_frame(scene, shading, mask=True)
            rmse[shading, sub] = error_stats(frame.color, truth, frame.mask & covered)["rmse"]
    for shading in ("flat", "gouraud", "phong"):
        series = [rmse[shading, s] for s in (1, 2, 3, 4)]
        assert all(a > b for a, b in zip(series, series[1:])), (shading, series)
    for sub in (1, 2, 3, 4):
        assert rmse["flat", sub] > rmse["gouraud", sub] > rmse["phong", sub], {k: v for k, v in rmse.items() if k[1] == sub}
    assert rmse["phong", 4] < 2 / 255  # a fine Phong sphere is the sphere, to 8 bits
