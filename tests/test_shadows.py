"""Cast shadows against the reference's shadow rays (tests/reference.py), in every model, under every light type.

The reference casts a ray from each point at which the model evaluates the formula (flat: the facet's
centroid; Gouraud: each vertex; Phong: the pixel's point) towards the light, against every face. Away
from the shadows' boundaries the renderer must agree with it at the guarantees table's bounds; the
pixels where the two disagree about visibility are counted, and must lie on a band around a boundary:
a map texel wide for Phong, one vertex's facets for Gouraud (its visibility colours its whole fan).
Figures measured on llvmpipe (EGL and OSMesa), 160², shadow tile 256².
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from checks import compare_shadowed, dilate, distance_to
from reference import render_reference, sphere_hits

# Measured: Phong at most 56 disagreeing pixels of 17,108 (0.33 %), all within 1 pixel of the reference's
# shadow boundary; flat none; Gouraud 0, or one vertex's fan (1,004 pixels, 6 facets) under the point light.
PHONG_DISAGREE_SHARE = 0.008
PHONG_BAND = 2
FAN_FACETS = 8


def _shadowed_scene(kind, size=160):
    from shadeview import (AmbientLight, Camera, DirectionalLight, Object, PointLight, RenderSettings, Scene,
                           SpotLight, make_primitive)

    lift = np.eye(4)
    lift[2, 3] = -0.8
    sphere = make_primitive("icosphere", subdivisions=2).transformed(np.diag([0.8, 0.8, 0.8, 1.0]))
    floor = make_primitive("plane", subdivisions=8, size=5.0).transformed(lift)  # the sphere rests on it
    light = {"directional": DirectionalLight((0.5, 0.3, -1.0), 0.8, shadows=True),
             "point": PointLight((1.2, 0.8, 2.2), 1.0, shadows=True),
             "spot": SpotLight((-1.0, -0.8, 2.5), (0.3, 0.25, -1.0), 1.0, cutoff=40.0, shadows=True),
             # past shadows.SPOT_SINGLE_MAX a spot's shadow is a cube's six faces, like a point light's
             "wide_spot": SpotLight((-1.0, -0.8, 2.5), (0.3, 0.25, -1.0), 1.0, cutoff=75.0, shadows=True)}[kind]
    return Scene(objects=(Object(sphere), Object(floor)), lights=(AmbientLight(0.15), light),
                 camera=Camera(eye=(0.0, -4.5, 3.2), target=(0.0, 0.0, -0.4), up=(0, 0, 1)),
                 render=RenderSettings(width=size, height=size))


def _without_shadows(scene):
    return scene.replace(lights=tuple(dataclasses.replace(light, shadows=False) if light.type != "ambient" else light
                                      for light in scene.lights))


def _boundary(region, domain):
    outside = domain & ~region
    return (region & dilate(outside)) | (outside & dilate(region))


@pytest.mark.parametrize("kind", ["directional", "point", "spot", "wide_spot"])
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_shadows_match_the_shadow_rays(renderer, shading, kind):
    scene = _shadowed_scene(kind)
    stats, frame, ref, disagree, shadowed, judged = compare_shadowed(renderer, scene, shading, min_covered=10000)
    assert stats["shadowed"] > 500, "the case casts too little shadow to test anything"
    if shading == "phong":
        assert stats["disagree"] <= PHONG_DISAGREE_SHARE * stats["judged"], stats
        band = distance_to(_boundary(shadowed, judged), disagree)
        assert band <= PHONG_BAND, f"pixels {band} px from any shadow boundary disagree about visibility"
    else:
        facets = np.unique(frame.face[disagree])
        assert len(facets) <= (2 if shading == "flat" else FAN_FACETS), (stats, facets)
        # each disagreeing facet touches the reference's shadow: its point lies on the boundary's band
        assert distance_to(shadowed, disagree) <= 40, stats


def test_no_shadow_code_without_shadows(renderer):
    """A light without shadows: the same key and picture as before shadows existed, and no shadow pass."""
    from shadeview.variants import key_for

    scene = _without_shadows(_shadowed_scene("point", 64))
    key = key_for(scene, "phong", obj=scene.objects[0])
    assert (key.dir_shadows, key.point_shadows, key.spot_shadows, key.shadow_views) == (0, 0, 0, 0)
    assert not any("SHADOW" in name for name in key.defines())
    before = renderer.shadow_passes
    renderer.render(scene, "phong")
    assert renderer.shadow_passes == before
    assert "u_shadow_map" not in renderer.programs.get(key).uniforms


@pytest.mark.parametrize("kind", ["directional", "point", "spot"])
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_a_convex_object_does_not_shadow_itself(renderer, shading, kind):
    """No acne: on a sphere alone, shadows change no pixel where N·L passes a grazing band (measured:
    2 pixels changed, at N·L below 0.0095, Phong under the directional light)."""
    from shadeview import AmbientLight, Camera, RenderSettings, Scene, make_primitive

    light = _shadowed_scene(kind).lights[1]
    scene = Scene(mesh=make_primitive("icosphere", subdivisions=3), lights=(AmbientLight(0.1), light),
                  camera=Camera(eye=(0.0, -4.0, 2.5), target=(0, 0, 0), up=(0, 0, 1)),
                  render=RenderSettings(width=256, height=256))
    frame = renderer.render_frame(scene, shading, mask=True, normal=True)
    plain = renderer.render(_without_shadows(scene), shading)
    _, P, _ = sphere_hits(scene.camera, 256, 256)
    to_light = (-np.asarray(light.direction, float) if kind == "directional" else np.asarray(light.position) - P)
    to_light = to_light / np.linalg.norm(to_light, axis=-1, keepdims=True)
    ndotl = (frame.normal * to_light).sum(axis=-1)
    changed = np.abs(frame.color - plain).max(axis=-1) > 0
    assert ((ndotl > 0.3) & frame.mask).sum() > 1500
    assert not (changed & (ndotl > 0.05)).any(), float(ndotl[changed].max())


@pytest.mark.parametrize("kind", ["directional", "point", "spot"])
def test_an_object_on_a_floor_casts_a_shadow_that_touches_it(renderer, kind):
    """No peter-panning: at 512², a cube resting on a floor; every floor pixel within 3 pixels of the cube
    that the shadow rays find in shadow is at most one pixel from the renderer's shadow (measured: 1)."""
    from shadeview import Camera, Object, RenderSettings, Scene, make_primitive

    up = np.eye(4)
    up[2, 3] = 0.5
    cube = make_primitive("cube", size=1.0).transformed(up)
    floor = make_primitive("plane", subdivisions=1, size=5.0)
    light = {"directional": _shadowed_scene("directional").lights[1]}.get(kind)
    if light is None:
        from shadeview import PointLight, SpotLight
        light = (PointLight((1.6, 1.0, 2.2), 1.0, shadows=True) if kind == "point" else
                 SpotLight((-1.2, -1.0, 2.5), (0.4, 0.35, -1.0), 1.0, cutoff=30.0, shadows=True))
    from shadeview import AmbientLight
    scene = Scene(objects=(Object(cube), Object(floor)), lights=(AmbientLight(0.1), light),
                  camera=Camera(eye=(0.0, -4.0, 3.0), target=(0, 0, 0.3), up=(0, 0, 1)),
                  render=RenderSettings(width=512, height=512))
    frame = renderer.render_frame(scene, "phong", mask=True, face=True)
    lit = renderer.render(_without_shadows(scene), "phong")
    ref, covered, ref_face, _ = render_reference(scene, "phong")
    ref_lit, *_ = render_reference(_without_shadows(scene), "phong")
    on_floor = (ref_face >= cube.n_faces) & (frame.face == ref_face)
    ref_shadow = on_floor & (np.abs(ref - ref_lit).max(axis=-1) > 1e-6)
    our_shadow = on_floor & (np.abs(frame.color - lit).max(axis=-1) > 1e-6)
    near = (ref_face >= 0) & (ref_face < cube.n_faces)
    for _ in range(3):
        near = dilate(near)
    contact = ref_shadow & near
    assert contact.sum() > 100, "the shadow does not reach the cube in the reference: the case tests nothing"
    assert distance_to(our_shadow, contact, square=True) <= 1


def test_scene_files_and_the_command_line(tmp_path):
    """``shadows = true`` per light, checked like the other keys; ``--shadows`` for every light."""
    import subprocess
    import sys

    from shadeview import Scene, SceneError

    scene = tmp_path / "s.toml"
    scene.write_text('[mesh]\nprimitive = "icosphere"\n[[lights]]\ntype = "directional"\ndirection = [0, 0, -1]\n'
                     'intensity = 1\nshadows = true\n[[lights]]\ntype = "ambient"\nintensity = 0.2\n')
    assert Scene.load(scene).lights[0].shadows is True
    bad = tmp_path / "bad.toml"
    bad.write_text(scene.read_text().replace("shadows = true", 'shadows = "yes"'))
    with pytest.raises(SceneError, match=r"lights\[0\]\.shadows"):
        Scene.load(bad)
    ambient = tmp_path / "ambient.toml"
    ambient.write_text('[mesh]\nprimitive = "cube"\n[[lights]]\ntype = "ambient"\nintensity = 1\nshadows = true\n')
    with pytest.raises(SceneError, match="shadows"):
        Scene.load(ambient)
    run = subprocess.run([sys.executable, "-m", "shadeview", "render", str(bad), "-o", "x.png"], cwd=tmp_path,
                         capture_output=True, text=True)
    assert run.returncode == 2 and run.stderr.count("\n") == 1 and "Traceback" not in run.stderr, run.stderr
    run = subprocess.run([sys.executable, "-m", "shadeview", "render", str(scene).replace("s.toml", "s.toml"),
                          "--shadows", "--size", "32x32", "-o", "x.png"], cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode == 0 and (tmp_path / "x.png").exists(), run.stderr


def test_the_shadow_map_is_kept_across_camera_moves(renderer):
    """Drawn once for the lights and objects: a camera move redraws nothing, a moved light redraws."""
    from shadeview import Camera

    scene = _shadowed_scene("point", 64)
    renderer.render(scene, "phong")
    before = renderer.shadow_passes
    for eye in ((0.0, -4.5, 3.2), (2.0, -3.0, 2.0), (-3.0, 1.0, 2.5)):
        renderer.render(scene.replace(camera=Camera(eye=eye, target=(0, 0, -0.4), up=(0, 0, 1))), "phong")
    assert renderer.shadow_passes == before
    moved = dataclasses.replace(scene.lights[1], position=(1.0, 0.5, 2.4))
    renderer.render(scene.replace(lights=(scene.lights[0], moved)), "phong")
    assert renderer.shadow_passes == before + 6  # a point light's six cube faces
