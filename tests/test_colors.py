"""The colour rule, I = C·(ka·ΣIa + Σ f·kd·Ip·N·L) + Σ f·ks·Ip·(R·V)^n, with C the
vertex colours interpolated per pixel times the diffuse texel, in all three
models, against the float64 reference (which interpolates the colours with the
exact perspective weights and samples the texture bilinearly in linear light)."""

from __future__ import annotations

import numpy as np
import pytest

from checks import compare_with_reference
from scenes import CAMERA, LIGHT_SETS, MATERIAL
from shadeview import Camera, Mesh, Object, RenderSettings, Scene, make_primitive
from shadeview.texture import Texture
from shadeview.variants import key_for

SHADINGS = ("flat", "gouraud", "phong")


def colored_sphere() -> Mesh:
    s = make_primitive("icosphere", subdivisions=3, normals="exact")
    colors = np.clip(0.5 + 0.5 * s.positions * [0.9, -0.7, 0.8], 0.0, 1.0)
    return Mesh.from_arrays(s.positions, s.faces, normals="exact", file_normals=s.vertex_normals, colors=colors)


def textured_sheet(uv_span=(0.0, 1.0), n=8) -> Mesh:
    """A 2 x 2 sheet in z = 0, facing +z, with texture coordinates spanning ``uv_span``."""
    t = np.linspace(-1.0, 1.0, n + 1)
    x, y = np.meshgrid(t, t)
    positions = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    lo, hi = uv_span
    uvs = lo + (positions[:, :2] + 1.0) / 2.0 * (hi - lo)
    i = np.arange(n)
    a = (i[:, None] * (n + 1) + i[None, :]).ravel()
    faces = np.concatenate([np.stack([a, a + 1, a + n + 2], 1), np.stack([a, a + n + 2, a + n + 1], 1)])
    normals = np.tile([0.0, 0.0, 1.0], (len(positions), 1))
    return Mesh.from_arrays(positions, faces, normals="file", file_normals=normals, uvs=uvs)


def pattern(h=6, w=8, seed=3) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (h, w, 3), dtype=np.uint8)


def _scene(objects, lights="mixed", camera=CAMERA, size=(96, 96)):
    return Scene(objects=tuple(objects), material=MATERIAL, lights=LIGHT_SETS[lights], camera=camera,
                 render=RenderSettings(width=size[0], height=size[1]))


SHEET_CAMERA = Camera(eye=(0.3, -0.4, 2.4), target=(0.05, 0.0, 0.0), fov=50)


@pytest.mark.parametrize("lights", ["mixed", "several_each"])
@pytest.mark.parametrize("shading", SHADINGS)
def test_vertex_colours(renderer, shading, lights):
    scene = _scene([Object(colored_sphere())], lights)
    assert key_for(scene, shading).vertex_color and not key_for(scene, shading).texture
    stats, frame, ref = compare_with_reference(renderer, scene, shading, min_covered=3000)
    # The colour shows: the picture is far from grey.
    spread = ref[frame.mask].max(axis=-1) - ref[frame.mask].min(axis=-1)
    assert spread.mean() > 0.05


# The GL weighs texels in reduced precision, the reference in float64: measured
# worst over these cases on EGL and OSMesa, p99 0.30/255 and RMSE 0.077/255.
TEX_P99 = 0.6 / 255
TEX_RMSE = 0.15 / 255


@pytest.mark.parametrize("wrap, span", [("repeat", (-0.6, 1.7)), ("clamp", (-0.3, 1.2)), ("repeat", (0.0, 1.0))])
@pytest.mark.parametrize("shading", SHADINGS)
def test_a_magnified_texture(renderer, shading, wrap, span):
    texture = Texture(pattern(), wrap, wrap)
    scene = _scene([Object(textured_sheet(span), texture=texture)], "point", camera=SHEET_CAMERA)
    key = key_for(scene, shading)
    assert key.texture and not key.vertex_color
    compare_with_reference(renderer, scene, shading, p99=TEX_P99, rmse=TEX_RMSE, min_covered=4000)


def _scaled_to(scale, offset):
    m = np.diag([scale, scale, scale, 1.0])
    m[:3, 3] = offset
    return m


@pytest.mark.parametrize("shading", SHADINGS)
def test_colours_textures_and_plain_objects_together(renderer, shading):
    sheet = textured_sheet((0.0, 1.0)).transformed(_scaled_to(0.8, (-0.9, 0.0, -0.6)))
    ball = colored_sphere().transformed(_scaled_to(0.6, (0.8, 0.1, 0.0)))
    plain = make_primitive("torus").transformed(_scaled_to(0.5, (0.0, -0.9, 0.3)))
    scene = _scene([Object(sheet, texture=Texture(pattern(4, 4), "clamp", "clamp")), Object(ball), Object(plain)],
                   "several_each")
    keys = {key_for(scene, shading, obj=o) for o in scene.objects}
    assert len(keys) == 3  # three variants: textured, coloured, plain
    compare_with_reference(renderer, scene, shading, p99=TEX_P99, rmse=TEX_RMSE, min_covered=2000)


@pytest.mark.parametrize("shading", SHADINGS)
def test_colour_multiplies_ambient_and_diffuse_only(renderer, shading):
    # A black surface colour leaves exactly the specular sum: the same picture as
    # the uncoloured mesh with ka = kd = 0.
    from shadeview import Material

    s = make_primitive("icosphere", subdivisions=3, normals="exact")
    black = Mesh.from_arrays(s.positions, s.faces, normals="exact", file_normals=s.vertex_normals,
                             colors=np.zeros_like(s.positions))
    coloured = _scene([Object(black)], "mixed").replace(material=Material(ka=0.5, kd=0.9, ks=(0.6, 0.5, 0.4)))
    stats, frame, ref = compare_with_reference(renderer, coloured, shading, min_covered=3000)
    specular = coloured.replace(objects=(Object(s),), material=Material(ka=0.0, kd=0.0, ks=(0.6, 0.5, 0.4)))
    alone = renderer.render(specular, shading)
    assert frame.color.max() > 0.3  # the highlight
    np.testing.assert_allclose(frame.color, alone, atol=2e-6)


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_scene_puts_a_texture_on_a_primitive(tmp_path, renderer, shading):
    from PIL import Image

    Image.fromarray(pattern(4, 8)).save(tmp_path / "map.png")
    (tmp_path / "s.toml").write_text('''
[[objects]]
mesh = { primitive = "plane", subdivisions = 4 }
texture = "map.png"
texture_wrap = "clamp"

[camera]
eye = [0.3, -0.4, 2.4]
target = [0.05, 0, 0]
[render]
width = 96
height = 96
''')
    scene = Scene.load(tmp_path / "s.toml").replace(lights=LIGHT_SETS["mixed"])
    assert scene.objects[0].texture.wrap_u == "clamp"
    # (A sphere would test less: near its poles and silhouette the texture is
    # minified, where the GL rightly blends mip levels and a level-0 reference does not.)
    compare_with_reference(renderer, scene, shading, p99=TEX_P99, rmse=TEX_RMSE, min_covered=3000)


def test_scene_texture_errors(tmp_path):
    from shadeview import SceneError

    (tmp_path / "a.toml").write_text('[[objects]]\nmesh = { primitive = "icosphere" }\ntexture = "map.png"\n')
    with pytest.raises(SceneError, match=r"objects\[0\]\.texture: .*map.png"):
        Scene.load(tmp_path / "a.toml")  # no such picture
    from PIL import Image

    Image.fromarray(pattern()).save(tmp_path / "map.png")
    with pytest.raises(SceneError, match=r"objects\[0\]\.texture: the mesh has no texture coordinates"):
        Scene.load(tmp_path / "a.toml")
