"""Colour management (README: "Colour management"): one rule a user can predict.

A white surface lit at full strength (one ambient light of 1, ka = 1) shows an
sRGB-coded 8-bit input's own value, within one step, in both output modes, for
every value 0–255 of each kind of input read from a real file: a texture, a PLY
vertex colour, an MTL colour factor. A glTF factor is linear by the format: it
shows its own value where colour is not managed and its sRGB encoding where it
is. The default manages colour for glTF files alone, and says so.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from gltf_files import Gltf
from scenes import SHADINGS
from shadeview import AmbientLight, Camera, Material, RenderSettings, Scene

N = 16  # a 16 x 16 grid of quads, one per 8-bit value
VALUES = np.arange(256)
# Every value in each channel, in three different orders, so that no channel hides behind another.
RGB = np.stack([VALUES, 255 - VALUES, (VALUES * 7 + 128) % 256], axis=1).astype(np.uint8)
SIZE = 288
EYE = 3.0
CAMERA = Camera(eye=(0.0, 0.0, EYE), target=(0.0, 0.0, 0.0), fov=40.0)
FULL = (AmbientLight((1.0, 1.0, 1.0)),)
WHITE = Material(ka=(1.0, 1.0, 1.0), kd=(0.0, 0.0, 0.0), ks=(0.0, 0.0, 0.0))
HALF = 0.4 / N  # each quad's half side: 80% of its cell, a gap around it


def _quads():
    """(positions, faces, value index per vertex): quad q = row * N + col, row 0 at the top, in z = 0."""
    positions, faces, owner = [], [], []
    for q in range(N * N):
        cx, cy = _center(q)
        base = len(positions)
        positions += [(cx - HALF, cy - HALF, 0.0), (cx + HALF, cy - HALF, 0.0),
                      (cx + HALF, cy + HALF, 0.0), (cx - HALF, cy + HALF, 0.0)]
        faces += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
        owner += [q] * 4
    return np.array(positions), np.array(faces), np.array(owner)


def _center(q):
    row, col = divmod(q, N)
    return -1.0 + (col + 0.5) * 2.0 / N, 1.0 - (row + 0.5) * 2.0 / N


def _pixels_of_each_quad():
    """(rows, cols, quad) of the pixels whose whole footprint lies well inside one quad, from the pinhole
    camera's geometry (not from anything the renderer says)."""
    half = math.tan(math.radians(CAMERA.fov) / 2.0) * EYE  # world half-height the frame shows in z = 0
    px = (np.arange(SIZE) + 0.5) / SIZE * 2.0 - 1.0
    x, y = px[None, :] * half, -px[:, None] * half
    cell = 2.0 / N
    col = np.floor((x + 1.0) / cell).astype(int)
    row = np.floor((1.0 - y) / cell).astype(int)
    inside = (col >= 0) & (col < N) & (row >= 0) & (row < N)
    cx, cy = -1.0 + (col + 0.5) * cell, 1.0 - (row + 0.5) * cell
    margin = 2.0 * half / SIZE * 1.5  # a pixel and a half from each edge
    inside &= (np.abs(x - cx) < HALF - margin) & (np.abs(y - cy) < HALF - margin)
    rows, cols = np.nonzero(inside)
    return rows, cols, (row * N + col)[rows, cols]


def _render(renderer, path, srgb, shading="phong", material=WHITE):
    scene = Scene.from_mesh(path).replace(material=material, lights=FULL, camera=CAMERA,
                                          render=RenderSettings(width=SIZE, height=SIZE, srgb=srgb))
    scene = scene.with_illumination("phong")  # ka·Ia = the factor exactly: the classic mapping (glTF's is pbr)
    assert scene.srgb is srgb
    image = renderer.render_image(scene, shading)
    rows, cols, quad = _pixels_of_each_quad()
    assert len(np.unique(quad)) == N * N, "some value has no pixel to show it"
    return image[rows, cols].astype(int), quad


def _ply(path):
    p, f, owner = _quads()
    lines = ["ply", "format ascii 1.0", f"element vertex {len(p)}", "property float x", "property float y",
             "property float z", "property uchar red", "property uchar green", "property uchar blue",
             f"element face {len(f)}", "property list uchar int vertex_indices", "end_header"]
    lines += [f"{x} {y} {z} {r} {g} {b}" for (x, y, z), (r, g, b) in zip(p, RGB[owner])]
    lines += [f"3 {a} {b} {c}" for a, b, c in f]
    path.write_text("\n".join(lines) + "\n")
    return path


def _obj(path, materials: list[str], uv_of_quad=None):
    """An OBJ of the quads, quad q using material ``materials[q % len]``, every corner of quad q at
    ``uv_of_quad(q)`` where given."""
    p, f, owner = _quads()
    lines = [f"mtllib {path.stem}.mtl"] + [f"v {x} {y} {z}" for x, y, z in p]
    if uv_of_quad is not None:
        lines += [f"vt {u} {v}" for u, v in (uv_of_quad(q) for q in range(N * N))]
    for q in range(N * N):
        lines.append(f"usemtl {materials[q % len(materials)]}")
        for a, b, c in f[2 * q:2 * q + 2] + 1:
            lines.append(f"f {a}/{q + 1} {b}/{q + 1} {c}/{q + 1}" if uv_of_quad else f"f {a} {b} {c}")
    path.write_text("\n".join(lines) + "\n")
    return path


def _check(got, quad, want, what):
    off = np.abs(got - want[quad])
    worst = np.unravel_index(off.argmax(), off.shape)
    assert off.max() <= 1, (f"{what}: value {want[quad][worst[0]]} shows as {got[worst[0]]} "
                            f"(quad {quad[worst[0]]})")


@pytest.mark.parametrize("srgb", [False, True])
@pytest.mark.parametrize("shading", SHADINGS)
def test_a_ply_vertex_colour_shows_its_own_value(tmp_path, renderer, shading, srgb):
    got, quad = _render(renderer, _ply(tmp_path / "values.ply"), srgb, shading)
    _check(got, quad, RGB.astype(int), f"PLY colour, srgb={srgb}, {shading}")


@pytest.mark.parametrize("srgb", [False, True])
@pytest.mark.parametrize("shading", SHADINGS)
def test_a_texel_shows_its_own_value(tmp_path, renderer, shading, srgb):
    Image.fromarray(RGB.reshape(N, N, 3)).save(tmp_path / "values.png")  # texel (row, col) = value row * N + col
    (tmp_path / "values.mtl").write_text("newmtl pic\nKa 1 1 1\nKd 0 0 0\nKs 0 0 0\nmap_Kd values.png\n")
    # Each quad reads one texel's centre at all its corners, where the bilinear filter returns that texel alone.
    path = _obj(tmp_path / "values.obj", ["pic"], lambda q: ((q % N + 0.5) / N, 1.0 - (q // N + 0.5) / N))
    got, quad = _render(renderer, path, srgb, shading)
    _check(got, quad, RGB.astype(int), f"texel, srgb={srgb}, {shading}")


@pytest.mark.parametrize("srgb", [False, True])
def test_an_mtl_colour_factor_shows_its_own_value(tmp_path, renderer, srgb):
    # MTL colours are sRGB-coded (as three.js reads them): Ka = v / 255 shows v in both modes.
    (tmp_path / "values.mtl").write_text("".join(
        f"newmtl m{q}\nKa {r / 255:.6f} {g / 255:.6f} {b / 255:.6f}\nKd 0 0 0\nKs 0 0 0\n"
        for q, (r, g, b) in enumerate(RGB)))
    path = _obj(tmp_path / "values.obj", [f"m{q}" for q in range(N * N)])
    scene = Scene.from_mesh(path)
    assert {o.material.color_space for o in scene.objects} == {"srgb"}
    got, quad = _render(renderer, path, srgb)
    _check(got, quad, RGB.astype(int), f"MTL factor, srgb={srgb}")


def _gltf_factors(path):
    g = Gltf()
    p, f, _ = _quads()
    prims = []
    for q, rgb in enumerate(RGB):
        prim = g.primitive(p[4 * q:4 * q + 4], f[2 * q:2 * q + 2] - 4 * q, NORMAL=np.tile([0.0, 0.0, 1.0], (4, 1)))
        prim["material"] = g.material(pbrMetallicRoughness={"baseColorFactor": [*(rgb / 255.0), 1.0],
                                                            "metallicFactor": 0.0})
        prims.append(prim)
    g.node(mesh=g.mesh(*prims))
    return g.write_glb(path)


@pytest.mark.parametrize("srgb", [False, True])
def test_a_gltf_factor_is_linear_as_the_format_defines(tmp_path, renderer, srgb):
    got, quad = _render(renderer, _gltf_factors(tmp_path / "values.glb"), srgb)
    linear = RGB / 255.0
    want = linear if not srgb else np.where(linear <= 0.0031308, linear * 12.92,
                                            1.055 * linear ** (1 / 2.4) - 0.055)
    _check(got, quad, np.rint(want * 255).astype(int), f"glTF factor, srgb={srgb}")


def test_the_default_manages_colour_for_gltf_alone(tmp_path):
    gltf = Scene.from_mesh(_gltf_factors(tmp_path / "values.glb"))
    ply = Scene.from_mesh(_ply(tmp_path / "values.ply"))
    assert gltf.render.srgb is None and gltf.srgb, "a bare glTF file renders as its format defines"
    assert ply.render.srgb is None and not ply.srgb, "a PLY's colours are shown as stored, the output linear"
    said = gltf.replace(render=RenderSettings(srgb=False))
    assert not said.srgb, "a scene that says srgb = false is not managed, glTF or not"
    both = Scene(objects=gltf.objects[:1] + ply.objects)
    assert both.srgb, "one glTF object makes the scene's default managed"
    (tmp_path / "scene.toml").write_text('[mesh]\npath = "values.glb"\n')
    assert Scene.load(tmp_path / "scene.toml").srgb
    (tmp_path / "linear.toml").write_text('[mesh]\npath = "values.glb"\n[render]\nsrgb = false\n')
    assert not Scene.load(tmp_path / "linear.toml").srgb


def test_the_status_line_says_which_rule_the_picture_follows(tmp_path):
    from shadeview.viewer.state import ViewerState

    assert "sRGB output (glTF's default)" in ViewerState(Scene.from_mesh(_gltf_factors(tmp_path / "v.glb"))).status()
    assert "linear output" in ViewerState(Scene.from_mesh(_ply(tmp_path / "v.ply"))).status()
    forced = Scene.from_mesh(_ply(tmp_path / "v.ply")).replace(render=RenderSettings(srgb=True))
    status = ViewerState(forced).status()
    assert "sRGB output" in status and "default" not in status


def test_grey_scenes_keep_their_linear_output(renderer):
    """No 8-bit input, no glTF: the default is today's linear output, byte for byte the srgb = false render."""
    from scenes import sphere_scene

    scene = sphere_scene("mixed", subdivisions=2)
    assert scene.render.srgb is None and not scene.srgb
    unset = renderer.render_image(scene, "phong")
    said = renderer.render_image(scene.replace(render=RenderSettings(width=scene.render.width,
                                                                     height=scene.render.height, srgb=False)), "phong")
    np.testing.assert_array_equal(unset, said)
