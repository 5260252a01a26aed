"""A material's alpha in all three models, against the float64 reference (README, "Alpha"):

    opacity = alpha × the diffuse texture's alpha (linear);
    mask: the pixel is discarded where opacity < alpha_cutoff, in the picture and every buffer;
    blend: c·opacity + behind·(1 − opacity), the blended objects drawn after the opaque ones, back to front.

The reference's rays go on past a masked-out hit, and it lays each blended object's nearest surface over
the opaque scene, the farthest first."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from checks import TEX_P99, TEX_RMSE, compare_with_reference
from gltf_files import SQUARE, SQUARE_FACES, SQUARE_UV, Gltf, square_file
from scenes import (ALPHA_CAMERA, LIGHT_SETS, MATERIAL, SHADINGS, SHEET_CAMERA, alpha_picture, alpha_sheet,
                    ball_behind, objects_scene, textured_sheet)
from shadeview import Camera, Material, MeshError, Object, RenderSettings, Scene, SceneError, make_primitive
from shadeview.core.errors import ShadeviewWarning
from shadeview.model.texture import Texture
from shadeview.io.loaders import load_parts
from shadeview.gpu.variants import key_for

# Textured alpha keeps the textured bounds (checks.py): measured worst on EGL and OSMesa, p99 0.25/255 and
# RMSE 0.069/255 (the glTF file's cut-out and blend; the sheet's mask 0.11/255 and 0.036/255, its blended
# texture 0.052/255 and 0.018/255), and every cut-out's edge agrees with the reference's pixel for pixel.
# Untextured alpha keeps the untextured bounds: worst p99 0.0002/255, RMSE 0.00004/255 (unclamped 0.00007/255).
ALPHA_TEX_P99 = TEX_P99
ALPHA_TEX_RMSE = TEX_RMSE


BALL = ball_behind().mesh.n_faces  # the ball's facets come first; a sheet's are numbered after them
SHEET = alpha_sheet().mesh.n_faces


def _scene(*objects):
    return objects_scene([ball_behind(), *objects], camera=ALPHA_CAMERA)


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_mask_cuts_holes_where_the_texture_is_below_the_cut_off(renderer, shading):
    scene = _scene(alpha_sheet(texture=alpha_picture(), alpha_mode="mask", alpha_cutoff=0.45, alpha=0.9))
    stats, frame, ref = compare_with_reference(renderer, scene, shading, p99=ALPHA_TEX_P99, rmse=ALPHA_TEX_RMSE,
                                               min_covered=3000)
    sheet = frame.face >= BALL
    ball = (frame.face >= 0) & ~sheet
    opaque = renderer.render_frame(_scene(alpha_sheet(texture=alpha_picture())), shading, face=True)
    hidden = opaque.face >= BALL
    assert sheet.sum() > 1500 and (hidden & ball).sum() > 300  # the holes show the ball the sheet hid
    buffers = renderer.render_frame(scene, shading, depth=True, normal=True)
    assert (buffers.depth[hidden & ball] > 4.0).all()  # the depth buffer sees the ball through the holes too


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_mirrored_cut_out_in_the_picture_and_the_facet_indices(renderer, shading):
    """A mask on a texture wrapped by mirrored repeat, several copies across the sheet: the buffers' programs
    fold the coordinates as the picture's do (compare_with_reference judges the facet indices too)."""
    picture = alpha_picture()
    mirrored = Texture(np.dstack([picture.image, picture.alpha]), "mirror", "mirror")
    sheet = Object(textured_sheet((-0.6, 1.7)), material=dataclasses.replace(MATERIAL, alpha_mode="mask"),
                   texture=mirrored)
    scene = objects_scene([sheet], camera=SHEET_CAMERA)
    assert key_for(scene, "face_id", obj=sheet).defines()["TEXTURE_MIRROR_U"] == 1
    frame = compare_with_reference(renderer, scene, shading, p99=ALPHA_TEX_P99, rmse=ALPHA_TEX_RMSE,
                                   min_covered=1500)[1]
    assert 0.2 < frame.mask.mean() < 0.8  # holes and texels kept, both


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_mask_keeps_an_opacity_equal_to_its_cut_off(renderer, shading):
    """The comparison is opacity < cut-off: alpha 0.5 at cut-off 0.5 stays, a little less is gone."""
    kept = compare_with_reference(renderer, _scene(alpha_sheet(alpha_mode="mask", alpha=0.5)), shading)[1]
    gone = compare_with_reference(renderer, _scene(alpha_sheet(alpha_mode="mask", alpha=0.499)), shading)[1]
    assert (kept.face >= BALL).sum() > 3000 and (gone.face >= BALL).sum() == 0


@pytest.mark.parametrize("alpha", [0.3, 0.7])
@pytest.mark.parametrize("shading", SHADINGS)
def test_a_blended_sheet_shows_what_is_behind(renderer, shading, alpha):
    scene = _scene(alpha_sheet(alpha_mode="blend", alpha=alpha))
    stats, frame, ref = compare_with_reference(renderer, scene, shading, min_covered=3000)
    opaque = renderer.render(_scene(alpha_sheet()), shading)
    behind = renderer.render(_scene(), shading)
    sheet = frame.face >= BALL
    np.testing.assert_allclose(frame.color[sheet], alpha * opaque[sheet] + (1 - alpha) * behind[sheet], atol=4e-6)
    bright = scene.replace(objects=(scene.objects[0], alpha_sheet(alpha_mode="blend", alpha=alpha, ke=(1.5, 0.2, 0.0))))
    compare_with_reference(renderer, bright, shading, clamp=False, min_covered=3000)  # unclamped layers blend too


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_blended_texture_shows_the_ball_by_its_alpha(renderer, shading):
    scene = _scene(alpha_sheet(texture=alpha_picture(), alpha_mode="blend", alpha=0.8))
    assert key_for(scene, shading, obj=scene.objects[1]).texture_alpha
    compare_with_reference(renderer, scene, shading, p99=ALPHA_TEX_P99, rmse=ALPHA_TEX_RMSE, min_covered=3000)


@pytest.mark.parametrize("shading", SHADINGS)
def test_blended_objects_are_drawn_back_to_front(renderer, shading):
    """Two sheets that overlap on screen, the near one listed first: drawn in the scene's order, the far one
    would cover the near one."""
    near = alpha_sheet(depth=1.6, shift=(0.5, 0.4), size=1.4, alpha_mode="blend", alpha=0.5, kd=(0.1, 0.7, 0.2))
    far = alpha_sheet(depth=0.9, shift=(-0.2, -0.1), size=1.6, alpha_mode="blend", alpha=0.6, kd=(0.8, 0.1, 0.1))
    scene = _scene(near, far)
    stats, frame, ref = compare_with_reference(renderer, scene, shading, min_covered=3000)
    assert ((frame.face >= BALL) & (frame.face < BALL + SHEET)).sum() > 500  # the near sheet over the far one


@pytest.mark.parametrize("shading", SHADINGS)
def test_an_opaque_material_ignores_its_alpha_and_compiles_as_before(renderer, shading):
    scene = _scene(alpha_sheet(texture=alpha_picture()))
    faded = _scene(alpha_sheet(texture=alpha_picture(), alpha=0.2, alpha_cutoff=0.9))
    key = key_for(faded, shading, obj=faded.objects[1])
    assert not any(name.startswith("ALPHA") or name == "HAS_TEXTURE_ALPHA" for name in key.defines())
    assert key == key_for(scene, shading, obj=scene.objects[1])
    np.testing.assert_array_equal(renderer.render(faded, shading), renderer.render(scene, shading))


def test_the_alpha_channel_still_means_coverage_and_the_8_bit_path_blends_alike(renderer):
    """The sheet half over the background: its pixels there are covered (alpha 1 wins by MAX), and the
    reference agrees on coverage (compare_with_reference); the RGBA8 target blends as the float one."""
    scene = _scene(alpha_sheet(alpha_mode="blend", alpha=0.4, shift=(1.2, 0.9)))
    frame = compare_with_reference(renderer, scene, "phong", min_covered=3000)[1]
    ball_only = renderer.render_frame(_scene(), "phong", mask=True)
    assert (frame.mask & ~ball_only.mask).sum() > 1000
    image = renderer.render_image(scene, "phong")
    assert np.abs(image.astype(int) - np.rint(frame.color * 255)).max() <= 1


@pytest.mark.parametrize("bad, key", [({"alpha": 1.5}, "alpha"), ({"alpha_mode": "glass"}, "alpha_mode"),
                                      ({"alpha_cutoff": float("nan")}, "alpha_cutoff"),
                                      ({"alpha_cutoff": -0.1}, "alpha_cutoff")])
def test_a_bad_alpha_value_is_one_line_naming_the_key(bad, key):
    mesh = make_primitive("icosphere", subdivisions=1)
    with pytest.raises(SceneError, match=rf"^<scene>: material\.{key}: ") as info:
        Scene(mesh=mesh, material=Material(**bad))
    assert "\n" not in str(info.value)
    with pytest.raises(SceneError, match=rf"s\.toml: objects\[0\]\.material\.{key}: "):
        Scene.from_dict({"objects": [{"mesh": {"primitive": "cube"}, "material": bad}]}, source="s.toml")


def test_scene_files_read_the_alpha_keys():
    scene = Scene.from_dict({"mesh": {"primitive": "plane"},
                             "material": {"alpha": 0.25, "alpha_mode": "mask", "alpha_cutoff": 0.2}})
    assert (scene.material.alpha, scene.material.alpha_mode, scene.material.alpha_cutoff) == (0.25, "mask", 0.2)
    assert dataclasses.replace(MATERIAL).alpha_mode == "opaque"


# --- what files say: glTF alphaMode, alphaCutoff and base colour alpha; MTL d and Tr ---------------------


def _alpha_mode_file(path):
    """AlphaBlendModeTest in small: an opaque square at the back, a MASK square with an RGBA picture
    (cut-off 0.4) and a BLEND square (base colour alpha 0.5) in front of it, side by side."""
    g = Gltf()
    picture = alpha_picture()
    rgba = np.concatenate([picture.image, picture.alpha[..., None]], axis=2)
    square = lambda: g.mesh({**g.primitive(SQUARE * 1.2, SQUARE_FACES, TEXCOORD_0=SQUARE_UV), "material": len(nodes)})
    nodes = []
    for translation, material in (([-0.9, -0.6, -0.5], {"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.3, 0.2, 0.1],
                                                                                   "metallicFactor": 0}}),
                                  ([-1.1, -0.5, 0.3], {"alphaMode": "MASK", "alphaCutoff": 0.4, "pbrMetallicRoughness": {
                                      "baseColorTexture": {"index": g.picture(rgba)}, "metallicFactor": 0}}),
                                  ([0.0, -0.5, 0.4], {"alphaMode": "BLEND", "pbrMetallicRoughness": {
                                      "baseColorFactor": [0.2, 0.5, 0.9, 0.5], "metallicFactor": 0}})):
        nodes.append(g.node(mesh=square(), translation=translation))
        g.material(**material)
    return g.write_gltf(path)


def test_a_gltf_files_alpha_modes(tmp_path):
    back, mask, blend = load_parts(_alpha_mode_file(tmp_path / "a.gltf"))
    assert back.material.alpha_mode == "opaque" and back.material.alpha == pytest.approx(0.1)
    assert (mask.material.alpha_mode, mask.material.alpha_cutoff, mask.material.alpha) == ("mask", 0.4, 1.0)
    assert (blend.material.alpha_mode, blend.material.alpha_cutoff, blend.material.alpha) == ("blend", 0.5, 0.5)
    np.testing.assert_array_equal(mask.texture.alpha, alpha_picture().alpha)  # the picture's alpha, as stored


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_gltf_files_cut_outs_show_holes_and_its_blend_what_is_behind(tmp_path, renderer, shading):
    scene = Scene.from_mesh(_alpha_mode_file(tmp_path / "a.gltf")).replace(
        lights=LIGHT_SETS["mixed"], camera=Camera(eye=(0.2, 0.1, 4.0), target=(0.0, 0.0, 0.0), fov=40),
        render=RenderSettings(width=96, height=96))
    frame = compare_with_reference(renderer, scene, shading, p99=ALPHA_TEX_P99, rmse=ALPHA_TEX_RMSE,
                                   min_covered=3000)[1]
    n = [o.mesh.n_faces for o in scene.objects]
    assert (frame.face < n[0]).sum() > 300  # the back square shows through the holes and the blend
    assert ((frame.face >= n[0]) & (frame.face < n[0] + n[1])).sum() > 300  # what the mask keeps


@pytest.mark.parametrize("field, value", [("alphaMode", "GLASS"), ("alphaCutoff", -1), ("alphaCutoff", "half")])
def test_a_bad_gltf_alpha_field_is_one_line_naming_it(tmp_path, field, value):
    g = square_file()
    g.doc["meshes"][0]["primitives"][0]["material"] = 0
    g.material(**{field: value})
    with pytest.raises(MeshError, match=rf"materials\[0\]\.{field}: ") as info:
        load_parts(g.write_gltf(tmp_path / "bad.gltf"))
    assert "\n" not in str(info.value)


def _obj_with(folder, mtl: str):
    (folder / "m.mtl").write_text(mtl)
    v = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    lines = ["mtllib m.mtl", "usemtl glass"] + [f"v {x} {y} {z}" for x, y, z in v] + ["f 1 2 3", "f 1 3 4"]
    (folder / "m.obj").write_text("\n".join(lines) + "\n")
    return folder / "m.obj"


@pytest.mark.parametrize("statement, alpha", [("d 0.25", 0.25), ("Tr 0.75", 0.25), ("d 0.25\nTr 0.5", 0.25),
                                              ("d 1", None)])
def test_mtl_d_and_tr_are_the_opacity(tmp_path, statement, alpha):
    (part,) = load_parts(_obj_with(tmp_path, f"newmtl glass\nKd 0.2 0.4 0.6\n{statement}\n"))
    if alpha is None:
        assert "alpha_mode" not in part.file_keys and part.material.alpha_mode == "opaque"  # opaque, as before
    else:
        assert part.material.alpha_mode == "blend" and part.material.alpha == pytest.approx(alpha)


def test_mtl_tr_1_alone_is_drawn_opaque_with_one_warning(tmp_path, renderer):
    """MeshLab and openMVS wrote Tr 1 for opaque: two materials saying so draw opaque, with one warning
    naming the convention; Tr 1 beside d follows d, and Tr 0.5 alone stays half transparent."""
    def two_squares(folder, tr):
        folder.mkdir()
        (folder / "m.mtl").write_text(f"newmtl glass\nKd 0.2 0.4 0.6\n{tr}\nnewmtl other\nKd 0.6 0.4 0.2\n{tr}.0\n")
        v = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (2, 0, 0), (2, 1, 0)]
        lines = ["mtllib m.mtl"] + [f"v {x} {y} {z}" for x, y, z in v] + ["usemtl glass", "f 1 2 3", "f 1 3 4",
                                                                            "usemtl other", "f 2 5 6", "f 2 6 3"]
        (folder / "m.obj").write_text("\n".join(lines) + "\n")
        return folder / "m.obj"

    path = two_squares(tmp_path / "tr", "Tr 1")
    with pytest.warns(ShadeviewWarning) as caught:
        parts = load_parts(path)
    said = [str(w.message) for w in caught if "Tr 1" in str(w.message)]
    assert len(said) == 1 and "invertTrProperty" in said[0] and "opaque" in said[0]
    assert len(parts) == 2 and all(p.material.alpha_mode == "opaque" and p.material.alpha == 1.0 for p in parts)
    size = RenderSettings(width=48, height=32)
    frame = renderer.render_frame(Scene.from_mesh(path).replace(render=size), "phong", mask=True)
    plain = renderer.render_frame(Scene.from_mesh(two_squares(tmp_path / "plain", "# no Tr")).replace(render=size), "phong")
    assert frame.mask.sum() > 150  # not an empty picture: the one the file draws without Tr
    np.testing.assert_array_equal(frame.color, plain.color)
    (beside,) = load_parts(_obj_with(tmp_path, "newmtl glass\nd 0.25\nTr 1\n"))
    assert beside.material.alpha == pytest.approx(0.25)
    (half,) = load_parts(_obj_with(tmp_path, "newmtl glass\nTr 0.5\n"))
    assert (half.material.alpha_mode, half.material.alpha) == ("blend", pytest.approx(0.5))


@pytest.mark.parametrize("statement, key", [("d 1.5", "d"), ("Tr -0.5", "Tr"), ("d half", "d")])
def test_a_bad_mtl_opacity_is_one_line_naming_it(tmp_path, statement, key):
    with pytest.raises(MeshError, match=rf"material glass: {key} must be a number in \[0, 1\]") as info:
        load_parts(_obj_with(tmp_path, f"newmtl glass\nKd 0.2 0.4 0.6\n{statement}\n"))
    assert "\n" not in str(info.value)


def test_a_picture_keeps_its_alpha_apart_and_linear(tmp_path):
    from PIL import Image

    from shadeview.model.texture import Texture

    rgba = np.dstack([alpha_picture().image, alpha_picture().alpha])
    Image.fromarray(rgba).save(tmp_path / "a.png")
    Image.fromarray(rgba[..., :3]).save(tmp_path / "rgb.png")
    opened = Texture.open(tmp_path / "a.png")
    np.testing.assert_array_equal(opened.image, rgba[..., :3])
    np.testing.assert_array_equal(opened.alpha, rgba[..., 3])  # as stored: never decoded from sRGB
    assert Texture.open(tmp_path / "rgb.png").alpha is None
    with pytest.raises(MeshError, match="alpha must be"):
        Texture(rgba[..., :3], alpha=rgba[:2, :, 3])


@pytest.mark.parametrize("shading", SHADINGS)
def test_the_faces_of_one_blended_object_are_not_sorted_and_write_no_depth(renderer, shading):
    """One object of two sheets, the near one's faces first: drawn in their own order with no depth writes,
    the far sheet is laid over the near one (the order README says is not sorted), not hidden behind it."""
    from shadeview import Object
    from shadeview.model.mesh import merge_meshes

    near, far = (alpha_sheet(depth=z, size=1.6).mesh for z in (1.6, 0.9))
    both = Object(merge_meshes([near, far], "two sheets"),
                  material=dataclasses.replace(MATERIAL, alpha_mode="blend", alpha=0.5, double_sided=False))
    frame = renderer.render_frame(_scene(both), shading, face=True)
    alone = renderer.render(_scene(dataclasses.replace(both, mesh=near)), shading)
    behind = renderer.render_frame(_scene(dataclasses.replace(both, mesh=far)), shading, face=True).face >= BALL
    over = (frame.face >= BALL) & behind
    assert over.sum() > 2000
    shows = np.abs(frame.color[over] - alone[over]).max(axis=-1) > 0.02
    assert shows.mean() > 0.95  # the far sheet shows over the near one, nearly everywhere (where the colours differ)


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_cut_out_on_the_second_texture_coordinates(renderer, shading):
    """The diffuse texture on uvs2 (the first set turned a quarter and tiled twice): its alpha is read on that
    set in the picture and in the facet indices' pass alike."""
    from shadeview import Mesh

    sheet = textured_sheet()
    second = np.stack([1.0 - sheet.uvs[:, 1], sheet.uvs[:, 0]], axis=1) * 2.0
    mesh = Mesh.from_arrays(sheet.positions, sheet.faces, normals="file", file_normals=sheet.vertex_normals,
                            uvs=sheet.uvs, uvs2=second)
    picture = alpha_picture()
    texture = Texture(np.dstack([picture.image, picture.alpha]), uv_set=1)
    obj = Object(mesh, material=dataclasses.replace(MATERIAL, alpha_mode="mask"), texture=texture)
    scene = objects_scene([obj], camera=SHEET_CAMERA)
    assert key_for(scene, "face_id", obj=obj).defines()["TEXTURE_UV2"] == 1
    frame = compare_with_reference(renderer, scene, shading, p99=ALPHA_TEX_P99, rmse=ALPHA_TEX_RMSE,
                                   min_covered=1500)[1]
    assert 0.2 < frame.mask.mean() < 0.8
