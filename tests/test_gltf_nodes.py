"""A glTF node's transform: normals follow its inverse transpose, and a
mirroring node keeps its facets facing out. Files built here with trimesh."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from checks import compare_with_reference, render_checked
from scenes import CAMERA, LIGHT_SETS, MATERIAL
from scenes import affine as _affine
from scenes import rotation as _rotation
from shadeview import RenderSettings, Scene, load_mesh, make_primitive




def _sphere_glb(path, transform, subdivisions=3, open_top=False):
    """A unit icosphere with its exact normals stored, under one node ``transform``;
    ``open_top`` cuts its cap away, so no inside-out repair of closed meshes can help."""
    src = make_primitive("icosphere", subdivisions=subdivisions)
    faces = src.faces
    if open_top:
        faces = faces[src.positions[faces].mean(axis=1)[:, 1] < 0.6]
    geom = trimesh.Trimesh(src.positions, faces, vertex_normals=src.positions, process=False)
    scene = trimesh.Scene()
    scene.add_geometry(geom, node_name="sphere", transform=transform)
    path.write_bytes(scene.export(file_type="glb"))
    return path


def _scene(mesh):
    return Scene(mesh=mesh, material=MATERIAL, lights=LIGHT_SETS["several_each"], camera=CAMERA,
                 render=RenderSettings(width=96, height=96))


def test_stored_normals_follow_a_non_uniform_node_scale(tmp_path, renderer):
    linear = _rotation((1, 2, 0.5), 0.7) @ np.diag([1.3, 0.8, 0.55])
    t = (0.1, -0.2, 0.3)
    mesh = load_mesh(_sphere_glb(tmp_path / "ellipsoid.glb", _affine(linear, t)), normals="file")
    # The ellipsoid x = A u + t has the implicit normal (A Aᵀ)⁻¹ (x − t): an independent formula.
    x = mesh.positions - t
    implicit = x @ np.linalg.inv(linear @ linear.T).T
    implicit /= np.linalg.norm(implicit, axis=1, keepdims=True)
    # The file stores float32: agreement to a few float32 steps.
    angle = np.degrees(np.arccos(np.clip(np.sum(mesh.vertex_normals * implicit, axis=1), -1, 1)))
    assert angle.max() < 1e-3, angle.max()
    for shading in ("gouraud", "phong"):
        compare_with_reference(renderer, _scene(mesh), shading, min_covered=2000)


def test_a_mirroring_node_keeps_an_open_mesh_facing_out(tmp_path):
    mirror = _affine(np.diag([1.0, 1.0, -1.0]) @ _rotation((1, 0, 0), 0.4))
    bowl = load_mesh(_sphere_glb(tmp_path / "bowl.glb", mirror, open_top=True), normals="angle")
    assert not bowl.is_closed
    centroids = bowl.positions[bowl.faces].mean(axis=1)
    assert (np.sum(bowl.face_normals * centroids, axis=1) > 0).all(), "facets face inwards"


def test_a_mirroring_node_is_not_inside_out(tmp_path, renderer):
    plain = load_mesh(_sphere_glb(tmp_path / "plain.glb", np.eye(4)), normals="angle")
    mirror = _affine(np.diag([-1.0, 1.0, 1.0]) @ _rotation((0, 1, 0), 0.3))
    mirrored = load_mesh(_sphere_glb(tmp_path / "mirrored.glb", mirror), normals="angle")
    centroids = mirrored.positions[mirrored.faces].mean(axis=1)
    assert (np.sum(mirrored.face_normals * centroids, axis=1) > 0).all(), "facets face inwards"
    assert (np.sum(mirrored.vertex_normals * mirrored.positions, axis=1) > 0.99).all()
    assert mirrored.is_closed
    for shading in ("flat", "gouraud", "phong"):
        compare_with_reference(renderer, _scene(mirrored), shading, min_covered=2000)
        # Culling back faces removes the far side only: an inside-out mesh would lose its front.
        culled = render_checked(renderer, _scene(mirrored), shading, cull=True)
        whole = render_checked(renderer, _scene(mirrored), shading)
        np.testing.assert_array_equal(culled.mask, whole.mask)
        assert np.abs(culled.color - whole.color).max() < 1e-6
    # The icosphere is symmetric under this mirror: the two files shade alike.
    a = render_checked(renderer, _scene(plain.transformed(mirror)), "phong").color
    b = render_checked(renderer, _scene(mirrored), "phong").color
    assert np.abs(a - b).max() < 1e-4


@pytest.mark.parametrize("shading", ["gouraud", "phong"])
def test_a_node_translation_moves_the_mesh_not_its_normals(tmp_path, renderer, shading):
    t = (3.0, -1.0, 2.0)
    mesh = load_mesh(_sphere_glb(tmp_path / "moved.glb", _affine(np.eye(3), t)), normals="file")
    np.testing.assert_allclose(mesh.center, t, atol=1e-6)
    np.testing.assert_allclose(mesh.vertex_normals, (mesh.positions - t) / np.linalg.norm(mesh.positions - t, axis=1,
                                                                                            keepdims=True), atol=1e-6)
