"""A glTF 2.0 file read directly into parts: its scene graph, instanced nodes and primitives, each with
its material, and how a node places its geometry; its cameras. No GL, no trimesh.

trimesh's reader dropped sparse accessors, instancing, texture transforms,
texture-coordinate sets and most material extensions before shadeview saw the
file; this one reads the JSON and numpy views of the buffers (``buffers``)
behind the checks of ``document``, and yields the RawParts trimesh's path yields.
``node_to_world`` puts a node's geometry where its transform says, normals and
winding included (trimesh's path uses it too).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from shadeview.core.errors import MeshError, warn
from shadeview.model.mesh import check_face_count, checked_tangents, transformed_tangents
from shadeview.io.loaders.gltf.buffers import Buffers, read_container
from shadeview.io.loaders.gltf.document import check_document, missing_pictures, parse_json
from shadeview.io.loaders.gltf.materials import GltfMaterials
from shadeview.io.loaders.gltf import draco, poses
from shadeview.io.loaders.records import RawPart

TRIANGLES, STRIP, FAN = 4, 5, 6
SKIPPED = {0: "points", 1: "lines", 2: "line loops", 3: "line strips"}
# Whatever a malformed file's JSON makes the reader trip on, beyond the checks it words itself.
MALFORMED = (TypeError, ValueError, KeyError, AttributeError, IndexError, OverflowError)


def read_parts(src: str) -> list[RawPart]:
    """A RawPart of every triangle primitive of ``src`` under every node of its scene, in world
    coordinates; a node with EXT_mesh_gpu_instancing gives its primitives in the mesh's own coordinates
    with an (N, 4, 4) world matrix per instance."""
    text, binary = read_container(src)
    doc = parse_json(text, src)
    try:
        check_document(doc, src)
        for name in missing_pictures(doc, src):
            warn(f"{src}: the picture {name} is missing; the material's factors are used without it")
        return _Reader(doc, src, binary).parts()
    except MeshError:
        raise
    except MALFORMED as exc:
        raise MeshError(f"{src}: a malformed glTF file (a field of the wrong type or value: "
                        f"{type(exc).__name__})") from None


class _Reader:
    def __init__(self, doc: dict, src: str, binary):
        self.doc, self.src = doc, src
        self.buffers = Buffers(doc, src, binary)
        self.materials = GltfMaterials(self.buffers)
        self.skipped: dict[str, str] = {}  # what a skipped primitive draws -> where it first is
        self._meshes: dict[tuple, list[tuple]] = {}

    def parts(self) -> list[RawPart]:
        parts, faces = [], 0
        nodes = scene_nodes(self.doc, self.src)
        worlds = dict(nodes)
        for node_index, world in nodes:
            node = self.doc["nodes"][node_index]
            if "mesh" not in node:
                continue
            name = node.get("name") if isinstance(node.get("name"), str) else f"node{node_index}"
            instances = instance_transforms(self.buffers, node, node_index, world)
            mesh = self.buffers.item("meshes", node["mesh"], f"nodes[{node_index}]")
            weights = poses.morph_weights(mesh, node, poses.targets_of(mesh), f"nodes[{node_index}]", self.src)
            skin = node.get("skin")
            for geom, skin_attrs in self._mesh(node["mesh"], node_index, weights, skin is not None):
                faces += len(geom.faces) * (1 if instances is None else len(instances))
                check_face_count(faces, self.src)  # instances multiply faces: bounded before they are drawn
                if skin is not None:  # in the world by its joints: glTF leaves the node's own transform unused
                    parts.append(self._skinned(geom, skin_attrs, skin, worlds, name, f"nodes[{node_index}]"))
                elif instances is None:
                    parts.append(self._placed(geom, world, name))
                else:  # the mesh in its own frame, drawn once per instance
                    parts.append(dataclasses.replace(geom, name=name, instances=instances))
        if not parts and self.skipped:
            what, where = next(iter(self.skipped.items()))
            raise MeshError(f"{self.src}: {where} draws {what}, and nothing in the file draws triangles")
        if not parts:
            raise MeshError(f"{self.src}: no node of the scene uses the file's meshes, so it shows nothing")
        if self.skipped:
            warn(f"{self.src}: skips the {', '.join(self.skipped)} it draws; only triangles are shown")
        animations = self.doc.get("animations")
        if isinstance(animations, list) and animations:
            warn(f"{self.src}: plays none of its {len(animations)} animation{'s' * (len(animations) > 1)}; it is "
                 "drawn still: morph targets at their default weights, skins at their joints' rest transforms")
        return parts

    def _skinned(self, geom: RawPart, skin_attrs, skin, worlds: dict, name: str, where: str) -> RawPart:
        """A skinned node's primitive posed by its joints' rest (node) transforms and inverse bind matrices."""
        matrices = poses.joint_matrices(self.buffers, skin, worlds, where)
        positions, normals, tangents = poses.skinned(geom.positions, geom.normals, geom.tangents, *skin_attrs,
                                                     matrices, self.src, where)
        return dataclasses.replace(geom, positions=positions, normals=normals, tangents=tangents, name=name)

    @staticmethod
    def _placed(geom: RawPart, transform, name: str) -> RawPart:
        positions, faces, normals = node_to_world(geom.positions, geom.faces, geom.normals, transform)
        tangents = transformed_tangents(geom.tangents, np.asarray(transform, dtype=np.float64)[:3, :3])
        return dataclasses.replace(geom, positions=positions, faces=faces, normals=normals, tangents=tangents, name=name)

    def _mesh(self, index, node_index: int, weights: np.ndarray, skinned: bool) -> list[tuple]:
        """(RawPart (no name yet) in the mesh's own coordinates, its (joints, weights) where ``skinned``, else
        None) of each triangle primitive of meshes[index], morphed at ``weights``: read once however many
        nodes draw it so."""
        key = (index, tuple(weights), skinned)
        if key not in self._meshes:
            mesh = self.buffers.item("meshes", index, f"nodes[{node_index}]")
            prims = mesh.get("primitives")
            if not isinstance(prims, list):
                raise MeshError(f"{self.src}: meshes[{index}].primitives must be a list")
            geoms = [self._primitive(p, f"meshes[{index}].primitives[{i}]", weights, skinned)
                     for i, p in enumerate(prims)]
            self._meshes[key] = [g for g in geoms if g is not None]
        return self._meshes[key]

    def _primitive(self, prim, where: str, weights: np.ndarray | None = None, skinned: bool = False):
        if not isinstance(prim, dict) or not isinstance(prim.get("attributes"), dict):
            raise MeshError(f"{self.src}: {where} has no attributes")
        mode = prim.get("mode", TRIANGLES)
        if mode in SKIPPED:
            self.skipped.setdefault(SKIPPED[mode], where)
            return None
        if mode not in (TRIANGLES, STRIP, FAN):
            raise MeshError(f"{self.src}: {where} has mode {mode!r}, which glTF does not define")
        attrs = prim["attributes"]
        draco.decode_primitive(self.buffers, prim, where)  # a compressed primitive's accessors, decoded
        positions = self._attribute(attrs, "POSITION", (3,), where)
        n = len(positions)
        if "indices" in prim:
            indices = self.buffers.accessor(prim["indices"], f"{where}.indices")
            if indices.shape[1] != 1 or indices.dtype.kind != "u":
                raise MeshError(f"{self.src}: {where}.indices must be unsigned integer scalars")
            indices = indices[:, 0].astype(np.int64)
        else:  # no indices: the vertices in order (glTF 2.0, 3.7.2.1)
            indices = np.arange(n, dtype=np.int64)
        faces = triangles(indices, mode)
        if not len(faces):
            return None
        normals = self._attribute(attrs, "NORMAL", (3,), where, n, optional=True)
        colors = self._attribute(attrs, "COLOR_0", (3, 4), where, n, optional=True)
        if colors is not None:
            colors = _unit(colors)[:, :3] if np.isfinite(colors).all() else None
        uv_sets = {}
        for key in attrs:
            if isinstance(key, str) and key.startswith("TEXCOORD_") and key[9:].isdigit():
                uv = self._attribute(attrs, key, (2,), where, n, optional=True)
                if uv is not None and np.isfinite(uv).all():
                    uv_sets[int(key[9:])] = uv.astype(np.float64)
        appearance, uvs, uvs2 = self.materials.part_appearance(prim, uv_sets)
        tangents = self._tangents(attrs, where, n)
        if weights is not None and weights.any():  # the still pose's morph (poses)
            posed = poses.morphed(self.buffers, prim, weights, where,
                                  {"POSITION": positions, "NORMAL": normals, "TANGENT": tangents})
            positions, normals, tangents = posed["POSITION"], posed["NORMAL"], posed["TANGENT"]
        skin = poses.skin_attributes(self.buffers, attrs, where, n) if skinned else None
        return RawPart(positions.astype(np.float64), faces, normals, colors, uvs, uvs2, tangents,
                       appearance=appearance), skin

    def _tangents(self, attrs: dict, where: str, n: int):
        """The primitive's TANGENT (unit xyz, w = ±1), or None: absent, or unfit (then computed, with a warning)."""
        t = self._attribute(attrs, "TANGENT", (4,), where, n, optional=True)
        if t is None:
            return None
        try:
            return checked_tangents(t.astype(np.float64), n, self.src)
        except MeshError:
            warn(f"{self.src}: {where}'s TANGENT holds vectors that are not unit or a w that is not ±1; "
                 "the tangents are computed from the texture coordinates instead")
            return None

    def _attribute(self, attrs: dict, key: str, widths, where: str, n: int | None = None, optional=False):
        """An attribute's (n, width) array, checked for its width and its count."""
        if key not in attrs:
            if optional:
                return None
            raise MeshError(f"{self.src}: {where} has no {key} attribute")
        a = self.buffers.accessor(attrs[key], f"{where}.attributes.{key}")
        if a.shape[1] not in widths:
            raise MeshError(f"{self.src}: {where}.attributes.{key} has {a.shape[1]} components, not {widths[0]}")
        if n is not None and len(a) != n:
            raise MeshError(f"{self.src}: {where}.attributes.{key} holds {len(a):,} values for {n:,} vertices")
        return a.astype(np.float64) if key == "NORMAL" else a


def _unit(values: np.ndarray) -> np.ndarray:
    """Colours in [0, 1]: floats clipped, integers the file forgot to mark normalized scaled by their type."""
    if values.dtype.kind in "iu":
        values = values / float(np.iinfo(values.dtype).max)
    return np.clip(values.astype(np.float64), 0.0, 1.0)


def triangles(indices: np.ndarray, mode: int) -> np.ndarray:
    """(F, 3) faces of a triangle list, strip or fan (glTF 2.0, 3.7.2.1): a strip's odd triangles
    swap their last two corners, so every triangle keeps the first one's winding."""
    n = len(indices)
    if mode == TRIANGLES:
        return indices[: n - n % 3].reshape(-1, 3)
    if n < 3:
        return np.zeros((0, 3), np.int64)
    i = np.arange(n - 2)
    if mode == STRIP:
        odd = i % 2
        return np.stack([indices[i], indices[i + 1 + odd], indices[i + 2 - odd]], axis=1)
    return np.stack([indices[i + 1], indices[i + 2], np.full(n - 2, indices[0])], axis=1)


def scene_nodes(doc: dict, src: str) -> list[tuple[int, np.ndarray]]:
    """(node index, world matrix) of every node of the file's scene: its default scene, else scene 0,
    else every root node; a node reached twice (a cycle, or two parents) is refused."""
    nodes = doc.get("nodes") or []
    scenes = doc.get("scenes")
    if not isinstance(nodes, list):
        raise MeshError(f"{src}: nodes must be a list")
    if isinstance(scenes, list) and scenes:
        pick = doc.get("scene", 0)
        if isinstance(pick, bool) or not isinstance(pick, int) or not 0 <= pick < len(scenes) \
                or not isinstance(scenes[pick], dict):
            raise MeshError(f"{src}: scene {pick!r} is not one of the file's {len(scenes)} scenes")
        roots = scenes[pick].get("nodes") or []
    else:
        children = {c for n in nodes if isinstance(n, dict) for c in (n.get("children") or [])}
        roots = [i for i in range(len(nodes)) if i not in children]
    out, seen = [], set()
    stack = [(r, np.eye(4)) for r in reversed(roots)]
    while stack:
        index, parent = stack.pop()
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(nodes) \
                or not isinstance(nodes[index], dict):
            raise MeshError(f"{src}: the scene names node {index!r}, which the file does not hold")
        if index in seen:
            raise MeshError(f"{src}: nodes[{index}] is reached twice (a cycle, or a node with two parents)")
        seen.add(index)
        world = parent @ local_matrix(nodes[index], f"nodes[{index}]", src)
        out.append((index, world))
        stack.extend((c, world) for c in reversed(nodes[index].get("children") or []))
    return out


def local_matrix(node: dict, where: str, src: str) -> np.ndarray:
    """A node's 4×4 transform: its column-major ``matrix``, else T·R·S of its translation, rotation
    (a unit quaternion x, y, z, w) and scale."""
    if "matrix" in node:
        m = np.asarray(node["matrix"], dtype=np.float64)
        if m.shape != (16,):
            raise MeshError(f"{src}: {where}.matrix must hold 16 numbers")
        m = m.reshape(4, 4).T
    else:
        m = trs(_vector(node, "translation", (0.0, 0.0, 0.0), where, src)[None],
                _vector(node, "rotation", (0.0, 0.0, 0.0, 1.0), where, src)[None],
                _vector(node, "scale", (1.0, 1.0, 1.0), where, src)[None], where, src)[0]
    if not np.isfinite(m).all():
        raise MeshError(f"{src}: NaN or Inf in {where}'s transform")
    return m


def _vector(node: dict, key: str, default, where: str, src: str) -> np.ndarray:
    v = np.asarray(node.get(key, default), dtype=np.float64)
    if v.shape != (len(default),):
        raise MeshError(f"{src}: {where}.{key} must hold {len(default)} numbers")
    return v


def trs(t: np.ndarray, r: np.ndarray, s: np.ndarray, where: str, src: str) -> np.ndarray:
    """(N, 4, 4) matrices T·R·S of N translations, quaternions (x, y, z, w) and scales."""
    length = np.linalg.norm(r, axis=1, keepdims=True)
    if not (length > 0).all():
        raise MeshError(f"{src}: {where} has a zero rotation quaternion")
    x, y, z, w = (r / length).T
    m = np.zeros((len(t), 4, 4))
    m[:, 0] = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w), t[:, 0]], axis=1)
    m[:, 1] = np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w), t[:, 1]], axis=1)
    m[:, 2] = np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y), t[:, 2]], axis=1)
    m[:, 3, 3] = 1.0
    m[:, :3, :3] *= s[:, None, :]  # R·S: column j scaled by s_j
    return m


def instance_transforms(buffers: Buffers, node: dict, index: int, world: np.ndarray) -> np.ndarray | None:
    """(N, 4, 4) world matrices, one for each instance of the node's EXT_mesh_gpu_instancing: world · T·R·S
    of its TRANSLATION, ROTATION and SCALE (the extension's rule: the instance's transform in the node's
    frame); None where the node has none. The renderer draws them from one copy of the mesh."""
    ext = (node.get("extensions") or {}).get("EXT_mesh_gpu_instancing")
    attrs = ext.get("attributes") if isinstance(ext, dict) else None
    if not isinstance(attrs, dict) or not attrs:
        return None
    where = f"nodes[{index}].extensions.EXT_mesh_gpu_instancing"
    arrays = {k: buffers.accessor(attrs[k], f"{where}.{k}") for k in ("TRANSLATION", "ROTATION", "SCALE") if k in attrs}
    counts = {len(a) for a in arrays.values()}
    if len(counts) != 1:
        raise MeshError(f"{buffers.src}: {where}'s attributes hold different numbers of instances")
    n = counts.pop()
    t = arrays.get("TRANSLATION", np.zeros((n, 3)))
    r = arrays.get("ROTATION", np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))
    s = arrays.get("SCALE", np.ones((n, 3)))
    if t.shape != (n, 3) or r.shape != (n, 4) or s.shape != (n, 3):
        raise MeshError(f"{buffers.src}: {where}: TRANSLATION and SCALE must be VEC3, ROTATION VEC4")
    m = trs(t.astype(np.float64), r.astype(np.float64), s.astype(np.float64), where, buffers.src)
    if not np.isfinite(m).all():
        raise MeshError(f"{buffers.src}: NaN or Inf in {where}")
    return world @ m


class FileCamera(NamedTuple):
    """A camera a file places: where it is and looks, its planes (far None: infinite), and its projection:
    a vertical ``fov`` in degrees, or the half height of an orthographic view (``ortho_half_height``)."""

    eye: tuple
    target: tuple
    up: tuple
    fov: float
    near: float
    far: float | None
    ortho_half_height: float | None = None


def read_cameras(src: str) -> list[FileCamera]:
    """Every camera a node of ``src``'s scene carries, in the order of those nodes, perspective and
    orthographic alike. A glTF camera looks down its node's -Z with +Y up."""
    text, binary = read_container(src)
    doc = parse_json(text, src)
    try:
        check_document(doc, src)
        cameras = doc.get("cameras") or []
        out = []
        for node_index, world in scene_nodes(doc, src):
            node = doc["nodes"][node_index]
            if "camera" not in node:
                continue
            index = node["camera"]
            if not isinstance(index, int) or not 0 <= index < len(cameras):
                raise MeshError(f"{src}: nodes[{node_index}] names camera {index!r}, which the file does not hold")
            out.append(_file_camera(cameras[index], np.asarray(world, dtype=np.float64), src, index))
        return out
    except MeshError:
        raise
    except MALFORMED as exc:
        raise MeshError(f"{src}: a malformed glTF camera (a field of the wrong type or value: "
                        f"{type(exc).__name__})") from None


def _file_camera(cam: dict, world: np.ndarray, src: str, index: int) -> FileCamera:
    kind = cam.get("type")
    if kind == "perspective":
        p = cam["perspective"]
        yfov, znear, zfar = float(p["yfov"]), float(p["znear"]), p.get("zfar")
        if not (0.0 < yfov < np.pi and znear > 0.0 and (zfar is None or float(zfar) > znear)):
            raise MeshError(f"{src}: cameras[{index}] has yfov {yfov}, znear {znear}, zfar {zfar}: not a usable view")
        return FileCamera(*_camera_pose(world, src, index), float(np.degrees(yfov)), znear,
                          None if zfar is None else float(zfar))
    if kind == "orthographic":
        return _orthographic(cam["orthographic"], world, src, index)
    raise MeshError(f"{src}: cameras[{index}] is {kind!r}; glTF cameras are perspective or orthographic")


def _orthographic(o: dict, world: np.ndarray, src: str, index: int) -> FileCamera:
    """An orthographic camera: ymag is the view's half height (as three.js and the sample viewer read it);
    its width is the frame's aspect times it, as a perspective camera's aspectRatio gives way to the frame's."""
    xmag, ymag, znear, zfar = float(o["xmag"]), float(o["ymag"]), float(o["znear"]), float(o["zfar"])
    if not (xmag != 0.0 and ymag > 0.0 and znear >= 0.0 and zfar > znear and np.isfinite([xmag, ymag, zfar]).all()):
        raise MeshError(f"{src}: cameras[{index}] has xmag {xmag}, ymag {ymag}, znear {znear}, zfar {zfar}: "
                        "not a usable orthographic view")
    # glTF allows znear 0 here (no divide by depth); a plane a hair ahead of the eye keeps what is behind it out.
    near = znear if znear > 0.0 else zfar * 1e-7
    return FileCamera(*_camera_pose(world, src, index), 45.0, near, zfar, ymag)


def _camera_pose(world: np.ndarray, src: str, index: int) -> tuple:
    """(eye, target, up) of a camera on a node of world matrix ``world``: it looks down the node's -Z."""
    eye = world[:3, 3]
    forward, up = world[:3, :3] @ [0.0, 0.0, -1.0], world[:3, :3] @ [0.0, 1.0, 0.0]
    length = float(np.linalg.norm(forward))
    if not (np.isfinite(world).all() and length > 0.0 and np.linalg.norm(np.cross(forward, up)) > 0.0):
        raise MeshError(f"{src}: the node of cameras[{index}] does not give it a direction")
    target = eye + forward / length  # any point ahead will do: only the direction counts
    return tuple(eye), tuple(target), tuple(up)


def node_to_world(vertices: np.ndarray, faces: np.ndarray, normals, transform: np.ndarray):
    """(positions, faces, normals) of a node's geometry under its 4×4 ``transform``: the normals (or None)
    by the inverse transpose, so they stay perpendicular under non-uniform scale, and the winding turned
    where the node mirrors, so the facets keep facing out."""
    t = np.asarray(transform, dtype=np.float64)
    # A mirroring node turns the facets inside out unless the winding turns too.
    if np.linalg.det(t[:3, :3]) < 0:
        faces = faces[:, [0, 2, 1]]
    normals = _transform_normals(normals, t[:3, :3]) if normals is not None else None
    return vertices @ t[:3, :3].T + t[:3, 3], faces, normals


def _transform_normals(normals: np.ndarray, linear: np.ndarray) -> np.ndarray:
    """Normals follow the inverse transpose so they stay perpendicular under non-uniform scale."""
    try:
        inv_t = np.linalg.inv(linear).T
    except np.linalg.LinAlgError:
        raise MeshError("a scene node has a singular transform") from None
    return normals @ inv_t.T
