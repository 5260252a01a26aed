"""glTF's still pose: morph targets at their default weights and skins at their joints' rest transforms,
the pose a viewer shows before it plays an animation (which shadeview never does). No GL, no trimesh.

``morph_weights`` picks a node's weights (its own, else its mesh's; glTF 2.0, 3.7.2.2), ``morphed`` adds
the weighted POSITION, NORMAL and TANGENT deltas of a primitive's targets (sparse accessors too, through
``buffers``); ``skin_attributes`` reads a primitive's JOINTS_n and WEIGHTS_n, ``joint_matrices`` a skin's
joints' world transforms times its inverse bind matrices and ``skinned`` blends them linearly per vertex
(glTF 2.0, 3.7.3): the result is in the world, the skinned node's own transform unused, as glTF says.
"""

from __future__ import annotations

import numpy as np

from shadeview.core.errors import MeshError
from shadeview.io.loaders.gltf.buffers import Buffers


def morph_weights(mesh: dict, node: dict, n_targets: int, where: str, src: str) -> np.ndarray:
    """The default weights of a mesh's ``n_targets`` morph targets as a node draws them: the node's
    ``weights``, else the mesh's, else zeros."""
    weights = node.get("weights", mesh.get("weights"))
    if weights is None:
        return np.zeros(n_targets)
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (n_targets,) or not np.isfinite(w).all():
        raise MeshError(f"{src}: {where} gives {len(weights) if isinstance(weights, list) else weights!r} morph "
                        f"weights for {n_targets} targets")
    return w


def targets_of(mesh: dict) -> int:
    """How many morph targets a mesh's primitives have (glTF: the same number in every primitive)."""
    counts = {len(p.get("targets") or []) for p in mesh.get("primitives") or [] if isinstance(p, dict)}
    return max(counts, default=0)


def morphed(buffers: Buffers, prim: dict, weights: np.ndarray, where: str, arrays: dict) -> dict:
    """``arrays`` (POSITION, NORMAL, TANGENT: (n, 3) or (n, 4) or None) with the primitive's targets'
    deltas added at ``weights``: TANGENT's xyz only, its w kept. A target the weights leave at 0 is not read."""
    targets = prim.get("targets") or []
    if not isinstance(targets, list):
        raise MeshError(f"{buffers.src}: {where}.targets must be a list")
    out = dict(arrays)
    for i, (target, w) in enumerate(zip(targets, weights)):
        if w == 0.0:
            continue
        if not isinstance(target, dict):
            raise MeshError(f"{buffers.src}: {where}.targets[{i}] must be an object")
        for key, base in arrays.items():
            if base is None or key not in target:
                continue
            delta = buffers.accessor(target[key], f"{where}.targets[{i}].{key}")
            if delta.shape != (len(base), 3):
                raise MeshError(f"{buffers.src}: {where}.targets[{i}].{key} holds {delta.shape[0]:,} values of "
                                f"{delta.shape[1]} components for {len(base):,} vertices; expected VEC3")
            moved = out[key].astype(np.float64).copy()
            moved[:, :3] += w * delta.astype(np.float64)
            out[key] = moved
    if out.get("NORMAL") is not arrays.get("NORMAL"):
        out["NORMAL"] = _unit(out["NORMAL"])
    if out.get("TANGENT") is not arrays.get("TANGENT"):
        t = out["TANGENT"]
        t[:, :3] = _unit(t[:, :3])
    return out


def skin_attributes(buffers: Buffers, attrs: dict, where: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(joints (n, 4k) int64, weights (n, 4k) float64, each row's weights summing to 1) of a primitive's
    JOINTS_0..k-1 and WEIGHTS_0..k-1; a vertex whose weights are all 0 keeps weight 1 on its first joint."""
    joints, weights, s = [], [], 0
    while f"JOINTS_{s}" in attrs and f"WEIGHTS_{s}" in attrs:
        j = buffers.accessor(attrs[f"JOINTS_{s}"], f"{where}.attributes.JOINTS_{s}")
        w = buffers.accessor(attrs[f"WEIGHTS_{s}"], f"{where}.attributes.WEIGHTS_{s}")
        if j.shape != (n, 4) or w.shape != (n, 4) or j.dtype.kind != "u":
            raise MeshError(f"{buffers.src}: {where}'s JOINTS_{s} and WEIGHTS_{s} must be VEC4 of its {n:,} vertices, "
                            "the joints unsigned integers")
        joints.append(j.astype(np.int64))
        weights.append(w.astype(np.float64))
        s += 1
    if not joints:
        raise MeshError(f"{buffers.src}: {where} is drawn by a skinned node but has no JOINTS_0 and WEIGHTS_0")
    j, w = np.concatenate(joints, axis=1), np.concatenate(weights, axis=1)
    if not np.isfinite(w).all() or (w < 0).any():
        raise MeshError(f"{buffers.src}: {where}'s WEIGHTS hold negative or non-finite values")
    total = w.sum(axis=1, keepdims=True)
    none = total[:, 0] <= 0.0
    w[none, 0], total[none] = 1.0, 1.0
    return j, w / total  # glTF asks for sums of 1; an exporter's rounding is normalised away


def joint_matrices(buffers: Buffers, skin_index, worlds: dict[int, np.ndarray], where: str) -> np.ndarray:
    """(J, 4, 4): each joint's world transform times its inverse bind matrix (identity where the skin gives none)."""
    skin = buffers.item("skins", skin_index, where)
    joints = skin.get("joints")
    if not isinstance(joints, list) or not joints:
        raise MeshError(f"{buffers.src}: skins[{skin_index}].joints must be a list of nodes")
    if "inverseBindMatrices" in skin:
        ibm = buffers.accessor(skin["inverseBindMatrices"], f"skins[{skin_index}].inverseBindMatrices")
        if ibm.shape != (len(joints), 16):
            raise MeshError(f"{buffers.src}: skins[{skin_index}].inverseBindMatrices holds {len(ibm):,} values of "
                            f"{ibm.shape[1]} components for {len(joints)} joints; expected MAT4")
        ibm = ibm.astype(np.float64).reshape(-1, 4, 4).transpose(0, 2, 1)  # column-major
    else:
        ibm = np.tile(np.eye(4), (len(joints), 1, 1))
    out = np.empty((len(joints), 4, 4))
    for i, joint in enumerate(joints):
        if joint not in worlds:
            raise MeshError(f"{buffers.src}: skins[{skin_index}].joints names node {joint!r}, which the scene does not hold")
        out[i] = worlds[joint] @ ibm[i]
    if not np.isfinite(out).all():
        raise MeshError(f"{buffers.src}: NaN or Inf in skins[{skin_index}]'s joint matrices")
    return out


def skinned(positions: np.ndarray, normals, tangents, joints: np.ndarray, weights: np.ndarray,
            matrices: np.ndarray, src: str, where: str):
    """(positions, normals, tangents) blended linearly by the joint ``matrices``: p' = Σ w·M·p per vertex;
    normals by the blend's cofactor matrix (its inverse transpose up to scale), tangents by its linear part."""
    if joints.size and int(joints.max()) >= len(matrices):
        raise MeshError(f"{src}: {where}'s JOINTS reach joint {int(joints.max())}, past the skin's {len(matrices)}")
    blend = np.einsum("vk,vkij->vij", weights, matrices[joints])  # (V, 4, 4)
    linear = blend[:, :3, :3]
    moved = np.einsum("vij,vj->vi", linear, positions) + blend[:, :3, 3]
    if normals is not None:
        c0, c1, c2 = linear[:, :, 0], linear[:, :, 1], linear[:, :, 2]
        cof = np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=2)
        normals = _unit(np.einsum("vij,vj->vi", cof, normals))
    if tangents is not None:
        tangents = tangents.astype(np.float64).copy()
        tangents[:, :3] = _unit(np.einsum("vij,vj->vi", linear, tangents[:, :3]))
    return moved, normals, tangents


def _unit(v: np.ndarray) -> np.ndarray:
    """Rows made unit length; a zero row stays zero (the mesh's own checks then word it)."""
    length = np.linalg.norm(v, axis=1, keepdims=True)
    return np.divide(v, length, out=np.zeros_like(v, dtype=np.float64), where=length > 0)
