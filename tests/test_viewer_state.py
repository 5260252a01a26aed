"""The viewer's state with no GL and no window: bindings, arcball, zoom and pan limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shadeview import AmbientLight, DirectionalLight, PointLight, Scene, make_primitive
from shadeview.viewer import orbit
from shadeview.viewer.bindings import BINDINGS, KEYMAP, help_lines, markdown_table
from shadeview.viewer.orbit import OrbitCamera, arcball_rotation
from shadeview.viewer.state import ViewerState


def _state():
    lights = (AmbientLight(0.2), PointLight((2, 2, 3), 1.0), DirectionalLight((0, -1, 0), 0.5))
    return ViewerState.for_scene(Scene.from_mesh(make_primitive("icosphere", subdivisions=1), lights=lights))


def test_every_binding_has_an_action_and_help():
    s = _state()
    for b in BINDINGS:
        assert callable(getattr(s, b.action)), b.action
        assert b.help
    assert len(KEYMAP) == sum(len(b.keys) for b in BINDINGS), "a key is bound twice"
    assert len(help_lines()) >= len(BINDINGS)


@pytest.mark.parametrize("keys, shading", [("F", "flat"), ("1", "flat"), ("G", "gouraud"), ("2", "gouraud"),
                                           ("P", "phong"), ("3", "phong"), ("g", "gouraud")])
def test_shading_keys(keys, shading):
    s = _state()
    s.shading = "flat" if shading != "flat" else "phong"
    assert s.press(keys)
    assert s.shading == shading


def test_tab_cycles_the_three_models():
    s = _state()
    s.shading = "flat"
    seen = []
    for _ in range(4):
        s.press("TAB")
        seen.append(s.shading)
    assert seen == ["gouraud", "phong", "flat", "gouraud"]


@pytest.mark.parametrize("key, attr", [("C", "compare"), ("W", "wireframe"), ("N", "normals"), ("B", "cull"),
                                       ("A", "ambient"), ("H", "show_help")])
def test_toggles(key, attr):
    s = _state()
    before = getattr(s, attr)
    s.press(key)
    assert getattr(s, attr) is (not before)
    s.press(key)
    assert getattr(s, attr) is before


def test_lights_cycle_all_then_each_alone_and_ambient_toggles():
    s = _state()
    types = []
    for _ in range(4):
        types.append([l.type for l in s.lights()])
        s.press("L")
    assert types == [["ambient", "point", "directional"], ["ambient", "point"], ["ambient", "directional"],
                     ["ambient", "point", "directional"]]
    s.press("L")  # the fourth press started the cycle again: back to all lights
    s.press("L")
    s.press("A")
    assert [l.type for l in s.lights()] == ["point", "directional"]
    assert [l.type for l in s.scene(64, 64).lights] == ["point", "directional"]


def test_shininess_keys_double_and_halve_within_bounds():
    s = _state()
    s.shininess = 32
    s.press("+")
    assert s.shininess == 64 and s.scene(8, 8).material.shininess == 64
    for _ in range(20):
        s.press("+")
    assert s.shininess == 4096
    for _ in range(30):
        s.press("-")
    assert s.shininess == 0
    s.press("+")
    assert s.shininess == 1


def test_screenshot_quit_and_unbound_keys():
    s = _state()
    s.press("S")
    assert s.screenshot_requested
    assert not s.press("Z") and not s.press("F12")
    s.press("ESCAPE")
    assert not s.running
    s = _state()
    s.press("Q")
    assert not s.running


def test_reset_camera_restores_the_start():
    s = _state()
    start = s.camera.eye.copy()
    s.camera.orbit((0, 0), (0.5, 0.2))
    s.camera.zoom(3)
    assert np.linalg.norm(s.camera.eye - start) > 0.1
    s.press("R")
    np.testing.assert_allclose(s.camera.eye, start, atol=1e-12)


def test_arcball_rotation_hand_computed():
    # From the centre to the right edge: a quarter turn about +Y.
    q = arcball_rotation((0.0, 0.0), (1.0, 0.0))
    np.testing.assert_allclose(q, [0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4)], atol=1e-12)
    # From the centre up to y = sin 30°: a 30° turn about -X (the top comes towards the viewer).
    q = arcball_rotation((0.0, 0.0), (0.0, 0.5))
    np.testing.assert_allclose(q, [-math.sin(math.pi / 12), 0.0, 0.0, math.cos(math.pi / 12)], atol=1e-12)
    # No motion, no rotation.
    np.testing.assert_allclose(arcball_rotation((0.3, 0.2), (0.3, 0.2)), [0, 0, 0, 1], atol=1e-15)


def test_orbit_moves_the_eye_around_the_target():
    from shadeview import Camera

    cam = OrbitCamera.from_camera(Camera(eye=(0, 0, 5), target=(0, 0, 0)), np.zeros(3), 1.0)
    np.testing.assert_allclose(cam.eye, [0, 0, 5], atol=1e-12)
    cam.orbit((0.0, 0.0), (1.0, 0.0))  # drag right: the object turns right, the eye goes to -X
    np.testing.assert_allclose(cam.eye, [-5, 0, 0], atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(cam.eye - cam.target), 5, atol=1e-12)
    np.testing.assert_allclose(cam.to_camera(Camera()).up, [0, 1, 0], atol=1e-9)


def test_zoom_limits():
    from shadeview import Camera

    cam = OrbitCamera.from_camera(Camera(eye=(0, 0, 5), target=(0, 0, 0)), np.zeros(3), 2.0)
    cam.zoom(1)
    assert math.isclose(cam.distance, 5 * orbit.ZOOM_STEP)
    cam.zoom(1000)
    assert math.isclose(cam.distance, orbit.MIN_DISTANCE * 2.0)
    cam.zoom(-1000)
    assert math.isclose(cam.distance, orbit.MAX_DISTANCE * 2.0)


def test_pan_follows_the_cursor_and_is_limited():
    from shadeview import Camera

    cam = OrbitCamera.from_camera(Camera(eye=(0, 0, 5), target=(0, 0, 0), fov=90), np.zeros(3), 1.0)
    cam.pan(0.1, 0.0)  # half-height at the target is 5·tan 45° = 5: moving 0.1 moves 0.5 units
    np.testing.assert_allclose(cam.target, [-0.5, 0, 0], atol=1e-12)
    for _ in range(1000):
        cam.pan(1.0, 1.0)
    assert math.isclose(np.linalg.norm(cam.target), orbit.MAX_PAN * 1.0)


def test_readme_key_table_is_generated_from_the_bindings():
    from conftest import ROOT

    assert markdown_table() in (ROOT / "README.md").read_text()
