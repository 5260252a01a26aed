"""The viewer's real window code and event loop, headless: GLFW's null platform
with an OSMesa context. Events go through the same callbacks GLFW calls."""

from __future__ import annotations

import io
import shutil
from collections import deque

import glfw
import numpy as np
import pytest
from PIL import Image

from conftest import ROOT
from reference import sphere_truth
from shadeview import AmbientLight, Camera, Material, PointLight, RenderSettings, Scene, make_primitive

SIZE = (160, 120)


@pytest.fixture
def make_viewer(osmesa_renderer, tmp_path):
    """Viewers on the null platform; the osmesa fixture skips where libosmesa6 is missing."""
    from shadeview.viewer.app import Viewer

    made = []

    def make(scene=None, plain=True, **kw):
        """``plain``: no gizmo and no start-up hint, so the window shows exactly the core renderer's picture."""
        scene = scene or _sphere_scene()
        v = Viewer(scene, size=kw.pop("size", SIZE), headless=True, out=io.StringIO(), **kw)
        if plain:
            v.state.show_axes = False
            v.state.dismiss_message()
        made.append(v)
        return v

    yield make
    for v in made:
        v.close()


def _sphere_scene(subdivisions=2, light=(0.7, 1.9, 4.0), ks=0.8):
    return Scene(mesh=make_primitive("icosphere", subdivisions=subdivisions),
                 material=Material(ka=0.1, kd=(0.5, 0.2, 0.2), ks=ks, shininess=40),
                 lights=(AmbientLight(0.2), PointLight(light, 1.0)), camera=Camera(eye=(0, 0, 3.5), fov=40),
                 render=RenderSettings(width=200, height=200))


def _press(v, key):
    v.window._on_key(v.window.handle, key, 0, glfw.PRESS, 0)


def _shown(v):
    v.step(0)
    return v.read_screen()


def _core(v):
    """The core renderer's picture for the viewer's state, as 8-bit."""
    w, h = v.fb_size
    scene = v.state.scene(w, h)
    return (np.clip(v.renderer.render(scene), 0, 1) * 255 + 0.5).astype(np.uint8)


@pytest.mark.parametrize("key, shading", [(glfw.KEY_F, "flat"), (glfw.KEY_G, "gouraud"), (glfw.KEY_P, "phong")])
def test_what_is_shown_is_the_core_renderers_image(make_viewer, key, shading):
    v = make_viewer()
    _press(v, key)
    shown = _shown(v)
    assert v.state.shading == shading and shown.shape == (SIZE[1], SIZE[0], 3)
    diff = np.abs(shown.astype(int) - _core(v).astype(int))
    assert diff.max() <= 1, diff.max()


def test_drag_scroll_and_tab_change_the_view_like_the_state_says(make_viewer):
    v = make_viewer()
    first = _shown(v)
    w = v.window
    w._on_cursor(w.handle, 80, 60)
    w._on_mouse_button(w.handle, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    w._on_cursor(w.handle, 120, 50)
    w._on_mouse_button(w.handle, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    w._on_scroll(w.handle, 0, 2)
    _press(v, glfw.KEY_TAB)
    shown = _shown(v)
    assert v.state.shading == "flat"
    assert np.abs(shown.astype(int) - first.astype(int)).max() > 50
    assert np.abs(shown.astype(int) - _core(v).astype(int)).max() <= 1
    # Right-drag pans: the sphere's centre of mass moves with the cursor.
    before = _centroid(shown)
    w._on_cursor(w.handle, 80, 60)
    w._on_mouse_button(w.handle, glfw.MOUSE_BUTTON_RIGHT, glfw.PRESS, 0)
    w._on_cursor(w.handle, 100, 60)
    w._on_mouse_button(w.handle, glfw.MOUSE_BUTTON_RIGHT, glfw.RELEASE, 0)
    after = _centroid(_shown(v))
    assert after[1] - before[1] > 10


def _centroid(img):
    ys, xs = np.nonzero(img.max(axis=-1) > 10)
    return ys.mean(), xs.mean()


def test_flat_has_facet_discontinuities_and_the_smooth_models_do_not(make_viewer):
    # Diffuse only: a steep specular edge is not a facet discontinuity.
    v = make_viewer(_sphere_scene(ks=0.0), size=(200, 200))
    jumps = {}
    for key, name in ((glfw.KEY_F, "flat"), (glfw.KEY_G, "gouraud"), (glfw.KEY_P, "phong")):
        _press(v, key)
        g = _shown(v).astype(float).mean(axis=-1)
        inside = g > 10
        dx = np.abs(np.diff(g, axis=1))[inside[:, 1:] & inside[:, :-1]]
        jumps[name] = float((dx > 4).mean())
    assert jumps["flat"] > 0.03
    assert jumps["gouraud"] < 0.02 and jumps["phong"] < 0.02
    assert jumps["flat"] > 3 * max(jumps["gouraud"], jumps["phong"])


def _highlight(img):
    """The specular blob around the brightest pixel: its mask and how far its edge is from a circle."""
    g = img.astype(float).mean(axis=-1) if img.dtype == np.uint8 else img.mean(axis=-1) * 255
    base = np.median(g[g > 10])
    m = (g - base) > 0.5 * (g.max() - base)
    peak = np.unravel_index(np.argmax(g), g.shape)
    blob = np.zeros_like(m)
    blob[peak] = True
    todo = deque([peak])
    while todo:
        y, x = todo.popleft()
        for yy, xx in ((y + 1, x), (y - 1, x), (y, x + 1), (y, x - 1)):
            if 0 <= yy < m.shape[0] and 0 <= xx < m.shape[1] and m[yy, xx] and not blob[yy, xx]:
                blob[yy, xx] = True
                todo.append((yy, xx))
    ys, xs = np.nonzero(blob)
    inner = blob & np.roll(blob, 1, 0) & np.roll(blob, -1, 0) & np.roll(blob, 1, 1) & np.roll(blob, -1, 1)
    ey, ex = np.nonzero(blob & ~inner)
    r = np.hypot(ey - ys.mean(), ex - xs.mean())
    return blob, float(r.std() / r.mean())


def test_the_phong_highlight_is_round_where_gouraud_is_not(make_viewer):
    scene = _sphere_scene()
    v = make_viewer(scene, size=(200, 200))
    truth, _ = sphere_truth(v.state.scene(200, 200))
    truth_blob, truth_cv = _highlight(truth)
    blobs = {}
    for key, name in ((glfw.KEY_G, "gouraud"), (glfw.KEY_P, "phong")):
        _press(v, key)
        blobs[name] = _highlight(_shown(v))

    def iou(a):
        return (a & truth_blob).sum() / (a | truth_blob).sum()

    (g_blob, g_cv), (p_blob, p_cv) = blobs["gouraud"], blobs["phong"]
    assert iou(p_blob) > 0.8 and p_cv < 1.3 * truth_cv + 0.01
    assert iou(g_blob) < 0.5 and g_cv > 1.5 * p_cv


def test_screenshot_matches_the_framebuffer_and_s_confirms_on_screen(make_viewer, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    v = make_viewer(plain=False)
    _press(v, glfw.KEY_D)  # the start-up hint goes
    _press(v, glfw.KEY_C)  # compare mode, labels, dividers and gizmo included: exactly what is shown
    _press(v, glfw.KEY_S)
    v.step(0)
    files = list(tmp_path.glob("shadeview-*.png"))
    assert len(files) == 1
    assert v.out.getvalue().strip() == str(files[0])
    assert v.state.message == f"saved {files[0].name}"
    confirmed = v.read_screen()
    _press(v, glfw.KEY_D)
    shown = _shown(v)
    np.testing.assert_array_equal(np.asarray(Image.open(files[0])), shown)
    assert np.abs(confirmed.astype(int) - shown).max() > 100  # the confirmation was on screen


def test_compare_mode_shows_three_labelled_models_with_one_camera(make_viewer):
    v = make_viewer(size=(300, 100))
    _press(v, glfw.KEY_C)
    shown = _shown(v)
    from shadeview.viewer.app import panels

    for i, ((x, pw), name) in enumerate(zip(panels(300, 3), ("flat", "gouraud", "phong"))):
        scene = v.state.scene(pw, 100)
        core = (np.clip(v.renderer.render(scene, name), 0, 1) * 255 + 0.5).astype(np.uint8)
        panel = shown[:, x : x + pw]
        label = np.zeros(panel.shape[:2], bool)
        label[:45] = True  # the label sits in the top strip
        if i > 0:  # a one-pixel divider, grey top to bottom, on the panel's first column
            assert (panel[:, 0] == 140).all(), name
            label[:, 0] = True
        assert np.abs(panel.astype(int) - core.astype(int))[~label].max() <= 1, name
        assert np.abs(panel.astype(int) - core.astype(int))[label].max() > 50, f"{name} has no label"


def test_overlays_and_culling_change_the_picture(make_viewer):
    v = make_viewer()
    plain = _shown(v)
    for key in (glfw.KEY_W, glfw.KEY_N, glfw.KEY_H):
        _press(v, key)
        changed = _shown(v)
        assert (np.abs(changed.astype(int) - plain.astype(int)).max(axis=-1) > 30).mean() > 0.005, key
        _press(v, key)
        for _ in range(20):  # the help of a small window has pages: H steps through them, then hides it
            if not v.state.show_help:
                break
            _press(v, key)
        np.testing.assert_array_equal(_shown(v), plain)
    _press(v, glfw.KEY_B)  # a closed sphere: culling changes nothing visible
    assert np.abs(_shown(v).astype(int) - plain.astype(int)).max() <= 1


def test_idle_draws_nothing(make_viewer):
    v = make_viewer()
    v.step(0)
    drawn = v.draws
    for _ in range(5):
        v.step(0)
    assert v.draws == drawn
    _press(v, glfw.KEY_G)
    v.step(0)
    assert v.draws == drawn + 1


def test_resizing_follows_the_framebuffer(make_viewer):
    v = make_viewer()
    glfw.set_window_size(v.window.handle, 100, 70)
    v.window._on_framebuffer_size(v.window.handle, *glfw.get_framebuffer_size(v.window.handle))
    shown = _shown(v)
    assert shown.shape == (70, 100, 3)
    assert np.abs(shown.astype(int) - _core(v).astype(int)).max() <= 1


def test_dropping_files(make_viewer, tmp_path):
    v = make_viewer()
    before = v.state.base.mesh.n_faces
    bad = tmp_path / "broken.obj"
    bad.write_bytes(b"\x00\x01garbage")
    v.window._on_drop(v.window.handle, [str(bad)])
    assert v.state.base.mesh.n_faces == before and "broken.obj" in v.state.message
    shown = _shown(v)  # the message is drawn, nothing crashed
    assert shown.shape == (SIZE[1], SIZE[0], 3)
    v.window._on_drop(v.window.handle, [str(ROOT / "meshes" / "torus-48x24.obj")])
    assert v.state.base.mesh.n_faces == 2304
    n_vertices = len(v.state.base.mesh.positions)
    assert v.state.message == f"loaded torus-48x24.obj: 2,304 triangles, {n_vertices:,} vertices"
    v.step(0)
    title = v.window.title
    assert title.startswith("shadeview | torus-48x24.obj | phong |") and f"{n_vertices:,} vertices" in title
    assert "headlight" in title  # a bare mesh file: its light rides with the camera
    _press(v, glfw.KEY_D)
    assert np.abs(_shown(v).astype(int) - _core(v).astype(int)).max() <= 1


def test_shader_edits_reload_live_and_errors_keep_the_last_good_program(make_viewer, tmp_path, capsys):
    shaders = tmp_path / "shaders"
    shutil.copytree(ROOT / "shaders", shaders)
    v = make_viewer(shader_root=shaders)
    _press(v, glfw.KEY_P)
    first = _shown(v)
    out = shaders / "output.glsl"
    out.write_text(_replace_once(out.read_text(), "return vec4(c, alpha);", "return vec4(1.0, 0.0, 0.0, 1.0);"))
    _shown(v)
    assert v.state.message == "shaders reloaded"
    _press(v, glfw.KEY_D)
    red = _shown(v)
    covered = first.max(axis=-1) > 10
    assert (red[covered] == [255, 0, 0]).all()
    (shaders / "illumination.glsl").write_text("this is not GLSL\n")
    after = _shown(v)
    # File, line and reason, and none of the compiler's banner; it stays until fixed or dismissed.
    assert v.state.message.startswith("shader error") and v.state.message_until is None
    assert "illumination.glsl line 1: illegal use of reserved word `this'" in v.state.message
    assert "=====" not in v.state.message
    assert "illumination.glsl" in capsys.readouterr().err
    assert (after[covered & (np.arange(after.shape[0])[:, None] < 60)] == [255, 0, 0]).all()  # still the red program


def test_quit_keys(make_viewer):
    for key in (glfw.KEY_Q, glfw.KEY_ESCAPE):
        v = make_viewer()
        _press(v, key)
        assert v.step(0) is False


def _replace_once(text: str, old: str, new: str) -> str:
    # An edit that silently matched nothing would make the test prove nothing.
    assert text.count(old) == 1, f"{old!r} is not in the shader exactly once"
    return text.replace(old, new)
