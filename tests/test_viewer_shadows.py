"""Cast shadows in the viewer, through the window's real callbacks (GLFW's null platform, OSMesa): Y turns
them on for the selected lights, a ctrl-drag moves the shadow with the light (the map drawn again), an orbit
moves the camera alone (the map kept)."""

from __future__ import annotations

import io

import glfw
import numpy as np
import pytest

from shadeview import AmbientLight, Camera, Material, Object, PointLight, RenderSettings, Scene, make_primitive

SIZE = (200, 160)


@pytest.fixture
def viewer(osmesa_renderer):
    from shadeview.viewer.app import Viewer

    floor = make_primitive("plane").transformed(np.diag([3.0, 3.0, 3.0, 1.0]))
    ball = make_primitive("icosphere", subdivisions=2).transformed(
        np.array([[0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 0.5, 0.5], [0, 0, 0, 1.0]]))
    scene = Scene(objects=(Object(floor), Object(ball)), material=Material(kd=0.7, ks=0.0),
                  lights=(AmbientLight(0.1), PointLight((0.6, 0.8, 3.0), 1.0)),
                  camera=Camera(eye=(0.0, -3.0, 3.0), target=(0, 0, 0.3), up=(0, 0, 1), fov=45),
                  render=RenderSettings(width=200, height=160))
    v = Viewer(scene, size=SIZE, headless=True, out=io.StringIO())
    v.state.show_axes = False
    v.state.dismiss_message()
    yield v
    v.close()


def _key(v, key, mods=0):
    v.window.on_glfw_key(v.window.handle, key, 0, glfw.PRESS, mods)


def _shown(v):
    v.state.dismiss_message()
    v.step(0)
    return v.read_screen()


def _core(v):
    return (np.clip(v.renderer.render(v.state.scene(*SIZE)), 0, 1) * 255 + 0.5).astype(np.uint8)


def test_y_casts_the_selected_lights_shadows_and_a_drag_moves_them(viewer):
    v = viewer
    plain = _shown(v)
    _key(v, glfw.KEY_Y)
    shadowed = _shown(v)
    assert all(getattr(l, "shadows", False) for l in v.state.lights() if l.type != "ambient")
    assert "shadows: 1 light" in v.state.status()
    darker = (plain.astype(int) - shadowed.astype(int)).max(axis=-1) > 30
    assert darker.sum() > 200, "no cast shadow on the floor"
    assert np.abs(shadowed.astype(int) - _core(v).astype(int)).max() <= 1  # the core renderer's picture
    passes = v.renderer.shadow_passes
    # A ctrl-drag turns the light: the shadow moves with it, the map drawn again.
    v.on_drag("light", (0.0, 0.0), (0.5, 0.2))
    moved = _shown(v)
    assert v.renderer.shadow_passes > passes
    now = (plain.astype(int) - moved.astype(int)).max(axis=-1) > 30
    assert (now != darker).sum() > 100, "the shadow did not move with the light"
    # An orbit moves the camera alone: the map is kept.
    passes = v.renderer.shadow_passes
    v.on_drag("orbit", (0.0, 0.0), (0.2, 0.0))
    _shown(v)
    assert v.renderer.shadow_passes == passes
    _key(v, glfw.KEY_Y)  # and off again
    assert not any(getattr(l, "shadows", False) for l in v.state.lights())
    v.on_drag("orbit", (0.2, 0.0), (0.0, 0.0))
    v.on_drag("light", (0.5, 0.2), (0.0, 0.0))
    assert np.abs(_shown(v).astype(int) - plain.astype(int)).max() <= 1
