"""glTF's still pose, on files the tests build: morph targets at their default weights (the mesh's, a node's
winning) on POSITION, NORMAL and TANGENT, sparse targets included; skins posed by their joints' rest
transforms times the inverse bind matrices, blended linearly; one warning that animations are not played.
Each is held against the same mesh posed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gltf_files import COMPONENT, Gltf
from shadeview import RenderSettings, Scene
from shadeview.core.errors import MeshError, ShadeviewWarning
from shadeview.io.loaders.gltf import read_parts

# SimpleMorph in small: a triangle whose apex target 0 lifts by 1 and target 1 pushes by 1 along +x.
TRIANGLE = np.array([[-0.5, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.5, 0.0]])
LIFT = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
PUSH = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
NORMALS = np.tile([0.0, 0.0, 1.0], (3, 1))
TANGENTS = np.tile([1.0, 0.0, 0.0, 1.0], (3, 1))


def _sparse_target(g: Gltf, n: int, at: list[int], values) -> int:
    """A VEC3 accessor of ``n`` zeros with no bufferView, ``values`` substituted at ``at`` (a sparse target)."""
    idx = g.view(np.asarray(at, np.uint32).tobytes())
    val = g.view(np.asarray(values, np.float32).tobytes())
    return g._add("accessors", {"componentType": COMPONENT[np.dtype("float32")], "count": n, "type": "VEC3",
                                "sparse": {"count": len(at), "indices": {"bufferView": idx, "componentType": 5125},
                                           "values": {"bufferView": val}}})


def _morph_file(path, mesh_weights=(1.0, 0.5), node_weights=None, sparse=False):
    g = Gltf()
    prim = g.primitive(TRIANGLE, [[0, 1, 2]], NORMAL=NORMALS, TANGENT=TANGENTS)
    lift = _sparse_target(g, 3, [2], [[0.0, 1.0, 0.0]]) if sparse else g.accessor(LIFT)
    prim["targets"] = [{"POSITION": lift, "NORMAL": g.accessor([[0.0, 0.0, 0.0]] * 2 + [[1.0, 0.0, 0.0]])},
                       {"POSITION": g.accessor(PUSH), "TANGENT": g.accessor([[0.0, 1.0, 0.0]] * 3)}]
    mesh = g.mesh(prim)
    if mesh_weights is not None:
        g.doc["meshes"][mesh]["weights"] = list(mesh_weights)
    fields = {} if node_weights is None else {"weights": list(node_weights)}
    g.node(mesh=mesh, **fields)
    return g.write_gltf(path)


def _posed_by_hand(w_lift, w_push):
    positions = TRIANGLE + w_lift * LIFT + w_push * PUSH
    normals = NORMALS + w_lift * np.array([[0, 0, 0], [0, 0, 0], [1.0, 0, 0]])
    tangents = TANGENTS.copy()
    tangents[:, :3] += w_push * np.array([0.0, 1.0, 0.0])
    unit = lambda v: v / np.linalg.norm(v, axis=1, keepdims=True)  # noqa: E731
    return positions, unit(normals), np.column_stack([unit(tangents[:, :3]), tangents[:, 3]])


@pytest.mark.parametrize("mesh_weights, node_weights, sparse, want", [
    ((1.0, 0.5), None, False, (1.0, 0.5)),  # the mesh's weights: the apex at y = 1.5, pushed 0.5 along x
    ((1.0, 0.5), None, True, (1.0, 0.5)),  # the same lift from a sparse target
    ((1.0, 0.5), (0.25, 0.0), False, (0.25, 0.0)),  # the node's weights win
    (None, None, False, (0.0, 0.0)),  # no weights: the base mesh
])
def test_morph_targets_at_their_default_weights(tmp_path, mesh_weights, node_weights, sparse, want):
    (part,) = read_parts(str(_morph_file(tmp_path / "m.gltf", mesh_weights, node_weights, sparse)))
    positions, normals, tangents = _posed_by_hand(*want)
    np.testing.assert_allclose(part.positions, positions, atol=1e-7)
    np.testing.assert_allclose(part.normals, normals, atol=1e-7)
    np.testing.assert_allclose(part.tangents, tangents, atol=1e-7)
    if want == (1.0, 0.5):
        assert part.positions[2, 1] == pytest.approx(1.5)  # SimpleMorph's apex, where its screenshot has it


def test_a_morphed_file_draws_as_the_hand_morphed_one(tmp_path, renderer):
    g = Gltf()
    positions, normals, tangents = _posed_by_hand(1.0, 0.5)
    g.node(mesh=g.mesh(g.primitive(positions, [[0, 1, 2]], NORMAL=normals, TANGENT=tangents)))
    by_hand = g.write_gltf(tmp_path / "hand.gltf")
    size = RenderSettings(width=64, height=64)
    scenes = [Scene.from_mesh(p).replace(render=size) for p in (_morph_file(tmp_path / "m.gltf"), by_hand)]
    assert scenes[0].camera == scenes[1].camera  # framed alike: the morph moved the bounds too
    np.testing.assert_allclose(renderer.render(scenes[0], "phong"), renderer.render(scenes[1], "phong"), atol=2e-6)


def test_wrong_morph_weights_are_one_line(tmp_path):
    with pytest.raises(MeshError, match=r"nodes\[0\] gives 3 morph weights for 2 targets") as info:
        read_parts(str(_morph_file(tmp_path / "m.gltf", node_weights=(1.0, 0.0, 0.0))))
    assert "\n" not in str(info.value)


# A bar along +y, 0.2 thick, with rings at y = 0, 1, 2: ring 0 on the root joint, ring 1 half on each,
# ring 2 on the second joint, which sits at y = 1 and is turned 90° about +z in the file's rest pose.
RING = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])  # (x, z)


def _bar():
    positions = np.array([[x, y, z] for y in (0.0, 1.0, 2.0) for x, z in RING])
    faces = []
    for r in range(2):
        for k in range(4):
            a, b = 4 * r + k, 4 * r + (k + 1) % 4
            faces += [[a, b + 4, b], [a, a + 4, b + 4]]
    normals = positions * [1.0, 0.0, 1.0]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    weights = np.array([[1.0, 0, 0, 0]] * 4 + [[0.5, 0.5, 0, 0]] * 4 + [[0.0, 1.0, 0, 0]] * 4)
    joints = np.array([[0, 1, 0, 0]] * 12)
    return positions, np.array(faces), normals, joints, weights


def _quarter_turn_z():
    h = math.radians(90) / 2
    return [0.0, 0.0, math.sin(h), math.cos(h)]


def _skinned_file(path, animations=0):
    positions, faces, normals, joints, weights = _bar()
    g = Gltf()
    prim = g.primitive(positions, faces, NORMAL=normals, JOINTS_0=g.accessor(joints, "uint8"),
                       WEIGHTS_0=g.accessor(weights))
    ibm = [np.eye(4), np.eye(4)]
    ibm[1][1, 3] = -1.0  # the second joint's bind pose: at y = 1, unturned
    g.doc["nodes"] = [{"mesh": 0, "skin": 0, "translation": [5.0, 0.0, 0.0]},  # glTF: this transform is unused
                      {"translation": [0.0, 0.0, -1.0], "children": [2]},  # the skeleton's parent moves it all
                      {"children": [3]},
                      {"translation": [0.0, 1.0, 0.0], "rotation": _quarter_turn_z()}]
    g.doc["scenes"][0]["nodes"] = [0, 1]
    g.mesh(prim)
    g.doc["skins"] = [{"joints": [2, 3], "inverseBindMatrices": g.accessor(np.stack([m.T.reshape(16) for m in ibm]))}]
    if animations:
        g.doc["animations"] = [{"channels": [], "samplers": []}] * animations
    return g.write_gltf(path)


def _bent_by_hand():
    """The bar bent by hand: ring 2 turned 90° about +z around (0, 1, 0), ring 1 halfway between its two
    poses (linear blend), all moved by the skeleton's parent (0, 0, -1)."""
    positions, faces, normals, *_ = _bar()
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90° about +z
    pivot = np.array([0.0, 1.0, 0.0])
    turned = (positions - pivot) @ turn.T + pivot
    w1 = np.repeat([0.0, 0.5, 1.0], 4)[:, None]
    posed = (1 - w1) * positions + w1 * turned + [0.0, 0.0, -1.0]
    blend = [(1 - w) * np.eye(3) + w * turn for w in w1[:, 0]]
    posed_normals = np.array([np.linalg.inv(m).T @ n for m, n in zip(blend, normals)])
    return posed, faces, posed_normals / np.linalg.norm(posed_normals, axis=1, keepdims=True)


def test_a_skin_is_posed_by_its_joints_rest_transforms_and_inverse_bind_matrices(tmp_path):
    (part,) = read_parts(str(_skinned_file(tmp_path / "s.gltf")))
    positions, faces, normals = _bent_by_hand()
    np.testing.assert_allclose(part.positions, positions, atol=1e-6)
    np.testing.assert_array_equal(part.faces, faces)
    np.testing.assert_allclose(part.normals, normals, atol=1e-6)
    np.testing.assert_allclose(part.positions[8:, 0].mean(), -1.0, atol=1e-6)  # the bar's top points along -x
    np.testing.assert_allclose(part.positions[8:, 1], 1.0 + RING[:, 0], atol=1e-6)


def test_a_skinned_file_draws_as_the_hand_posed_one(tmp_path, renderer):
    positions, faces, normals = _bent_by_hand()
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(positions, faces, NORMAL=normals)))
    by_hand = g.write_gltf(tmp_path / "hand.gltf")
    size = RenderSettings(width=64, height=64)
    scenes = [Scene.from_mesh(p).replace(render=size) for p in (_skinned_file(tmp_path / "s.gltf"), by_hand)]
    np.testing.assert_allclose(renderer.render(scenes[0], "phong"), renderer.render(scenes[1], "phong"), atol=2e-6)


def test_animations_are_not_played_and_one_warning_says_so(tmp_path):
    with pytest.warns(ShadeviewWarning) as caught:
        read_parts(str(_skinned_file(tmp_path / "a.gltf", animations=2)))
        read_parts(str(_skinned_file(tmp_path / "a.gltf", animations=2)))  # read again in the same run
    said = [str(w.message) for w in caught if "animation" in str(w.message)]
    assert len(said) == 1 and "plays none of its 2 animations" in said[0] and "rest transforms" in said[0]


def test_a_skin_naming_a_joint_past_its_own_is_one_line(tmp_path):
    path = _skinned_file(tmp_path / "s.gltf")
    import json

    doc = json.loads(path.read_text())
    doc["skins"][0]["joints"] = [2]
    doc["skins"][0].pop("inverseBindMatrices")
    path.write_text(json.dumps(doc))
    with pytest.raises(MeshError, match="JOINTS reach joint 1, past the skin's 1") as info:
        read_parts(str(path))
    assert "\n" not in str(info.value)
