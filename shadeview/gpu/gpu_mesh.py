"""A mesh's GPU buffers, uploaded once and only as the shading model needs them.

Gouraud and Phong draw the indexed mesh: positions, vertex normals, indices.
Flat shading draws a re-indexed copy in which every facet owns its provoking
(last) vertex, whose attributes are the facet's centroid and normal, so the
facet's intensity is computed once there and rides on a ``flat`` varying.
Positions are sent relative to the mesh centre, converted from float64 once.
An instanced object adds one per-instance buffer (divisor 1) beside the mesh's,
made on the host in float64 (``InstanceGroup``): each instance's model matrix,
its translation relative to the object's centre, the inverse transpose of its
linear part for the normals, and its first facet's number.
"""

from __future__ import annotations

import weakref
from functools import cached_property

import moderngl
import numpy as np

from shadeview.model.mesh import Mesh

# Which buffer feeds each vertex attribute, and the index buffer, per layout.
LAYOUTS = {
    "smooth": ({"a_pos": "positions", "a_normal": "normals", "a_color": "colors", "a_uv": "uvs", "a_uv2": "uvs2",
                "a_tangent": "tangents"}, "indices"),
    "flat": ({"a_pos": "flat_positions", "a_centroid": "flat_centroids", "a_face_normal": "flat_face_normals",
              "a_normal": "flat_face_normals", "a_color": "flat_colors", "a_uv": "flat_uvs", "a_uv2": "flat_uvs2",
              "a_centroid_uv": "flat_centroid_uvs", "a_centroid_uv2": "flat_centroid_uvs2"},
             "flat_indices"),
}
FORMATS = {"a_uv": "2f", "a_uv2": "2f", "a_tangent": "4f",
           "a_centroid_uv": "2f", "a_centroid_uv2": "2f"}  # every other attribute is a vec3
# The per-instance attributes, in the order of one instance's record, with their float counts.
INSTANCE_ATTRIBUTES = (("a_model", 16), ("a_normal_matrix", 9), ("a_face_base", 1))
MAX_BATCHES = 8  # instance buffers kept for objects drawn together, per mesh (a viewer's changing visible sets)


def instance_records(instances: np.ndarray, mesh_center: np.ndarray, center: np.ndarray,
                     n_faces: int) -> np.ndarray:
    """(N, 26) float64 records of ``INSTANCE_ATTRIBUTES`` (GLSL's matrices column by column): the model
    matrix that takes positions relative to the mesh's centre to positions relative to ``center`` (the
    object's), in float64 so that only the small result is rounded; inv(A)^T of its linear part A; and
    k·F, instance k's first facet within its object."""
    linear = instances[:, :3, :3]
    model = np.zeros((len(instances), 4, 4))
    model[:, :3, :3] = linear
    model[:, :3, 3] = linear @ mesh_center + instances[:, :3, 3] - center
    model[:, 3, 3] = 1.0
    normal = np.linalg.inv(linear)  # inv(A)^T, stored column by column: inv(A) row by row
    base = np.arange(len(instances), dtype=np.float64) * n_faces
    return np.concatenate([model.transpose(0, 2, 1).reshape(-1, 16), normal.reshape(-1, 9), base[:, None]], axis=1)


class InstanceGroup:
    """The instances of one object that one draw call covers: those that keep the winding, or those
    that mirror it (drawn with the front face turned, so culling and two-sided lighting stay right)."""

    def __init__(self, ctx: moderngl.Context, records: np.ndarray, mirrored: bool):
        self.buffer = ctx.buffer(np.ascontiguousarray(records, dtype="f4"))
        self.count = len(records)
        self.mirrored = mirrored

    def content(self, program: moderngl.Program) -> tuple:
        """The vertex array's entry for this buffer: the attributes the program reads, padding for the rest."""
        names = [n for n, _ in INSTANCE_ATTRIBUTES if n in program and isinstance(program[n], moderngl.Attribute)]
        fmt = " ".join(f"{k}f" if n in names else f"{4 * k}x" for n, k in INSTANCE_ATTRIBUTES)
        return (self.buffer, fmt + "/i", *names)


def flat_layout(faces: np.ndarray, n_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """Re-index ``faces`` so that face f's last corner is a vertex of its own, numbered f.

    Returns ``source`` (which original vertex each new vertex copies; the first
    F are the provoking copies, then the vertices that are no face's last
    corner) and the new (F, 3) faces, winding unchanged.
    """
    n_faces = len(faces)
    last = faces[:, 2]
    first_face = np.full(n_vertices, -1, dtype=np.int64)
    first_face[last[::-1]] = np.arange(n_faces - 1, -1, -1)  # the smallest face index wins
    extra = np.flatnonzero(first_face < 0)
    canonical = first_face
    canonical[extra] = n_faces + np.arange(len(extra))
    source = np.concatenate([last, extra])
    new_faces = np.stack([canonical[faces[:, 0]], canonical[faces[:, 1]], np.arange(n_faces)], axis=1)
    return source, new_faces


class GpuMesh:
    def __init__(self, ctx: moderngl.Context, mesh: Mesh):
        self.ctx = ctx
        self._mesh = weakref.ref(mesh)
        self.n_faces = mesh.n_faces
        self.origin = mesh.center.copy()
        self._buffers: dict[str, moderngl.Buffer] = {}
        self._vaos: dict[tuple, moderngl.VertexArray] = {}
        # (id of each object's instances, ...) -> (weakrefs to them, their groups): one entry per object
        # drawn alone, and the last few batches of objects drawn together (their visible set changes).
        self._instances: dict[tuple, tuple] = {}
        self._batches: list[tuple] = []  # the batches' keys, least recently used first
        self.uploads = 0  # for tests: buffers sent to the GPU

    @property
    def uploaded(self) -> tuple[str, ...]:
        """The names of the buffers on the GPU so far: each is uploaded when a program first reads it."""
        return tuple(self._buffers)

    def alive_for(self, mesh: Mesh) -> bool:
        return self._mesh() is mesh

    @property
    def mesh(self) -> Mesh:
        m = self._mesh()
        assert m is not None, "GpuMesh outlived its Mesh"
        return m

    @cached_property
    def _flat(self) -> tuple[np.ndarray, np.ndarray]:
        return flat_layout(self.mesh.faces, len(self.mesh.positions))

    def buffer(self, name: str) -> moderngl.Buffer:
        buf = self._buffers.get(name)
        if buf is None:
            # The array itself, not a bytes copy of it: moderngl reads any C-contiguous buffer.
            buf = self._buffers[name] = self.ctx.buffer(np.ascontiguousarray(self._host_data(name)))
            self.uploads += 1
        return buf

    def _host_data(self, name: str) -> np.ndarray:
        m = self.mesh
        if name == "positions":
            return (m.positions - self.origin).astype("f4", copy=False)
        if name == "normals":
            return m.vertex_normals.astype("f4", copy=False)
        if name == "indices":
            return m.faces.astype("u4", copy=False)
        if name in ("colors", "uvs", "uvs2", "tangents"):
            return getattr(m, name).astype("f4", copy=False)
        source, faces = self._flat
        if name in ("flat_colors", "flat_uvs", "flat_uvs2"):  # the colour varies per pixel: every corner keeps its own
            return getattr(m, name[5:])[source].astype("f4", copy=False)
        if name == "flat_positions":
            return (m.positions[source] - self.origin).astype("f4", copy=False)
        if name == "flat_indices":
            return faces.astype("u4", copy=False)
        if name in ("flat_centroid_uvs", "flat_centroid_uvs2"):
            # The facet's centroid's texture coordinates, where flat shading reads its material pictures: the
            # corners' mean, as the UVs are affine across the facet.
            data = np.zeros((len(source), 2), "f4")
            data[: self.n_faces] = getattr(m, name[14:])[m.faces].mean(axis=1)
            return data
        if name in ("flat_centroids", "flat_face_normals"):
            # Vertex f carries facet f's values; the vertices past F provoke no facet.
            data = np.zeros((len(source), 3), "f4")
            if name == "flat_centroids":
                data[: self.n_faces] = m.positions[m.faces].mean(axis=1) - self.origin
            else:
                data[: self.n_faces] = m.face_normals
            return data
        raise KeyError(name)

    def instance_groups(self, instances: tuple[np.ndarray, ...], center: np.ndarray) -> list[InstanceGroup]:
        """The per-instance buffers of the objects that draw this mesh at ``instances`` (one array of
        matrices per object, their records relative to ``center``), uploaded once: one group of the
        instances that keep the winding, one of those that mirror it."""
        key = tuple(id(a) for a in instances)
        entry = self._instances.get(key)
        if entry is not None and all(ref() is a for ref, a in zip(entry[0], instances)):
            if len(key) > 1:
                self._batches.remove(key)
                self._batches.append(key)
            return entry[1]
        stale = [k for k, (refs, _) in self._instances.items() if k == key or any(r() is None for r in refs)]
        for k in stale:
            self._drop_instances(k)  # instances gone, or their ids reused by new ones
        records = np.concatenate([instance_records(a, self.origin, center, self.n_faces) for a in instances])
        mirrored = np.concatenate([np.linalg.det(a[:, :3, :3]) < 0 for a in instances])
        groups = [InstanceGroup(self.ctx, records[mirrored == side], bool(side))
                  for side in (False, True) if (mirrored == side).any()]
        self.uploads += len(groups)
        self._instances[key] = (tuple(weakref.ref(a) for a in instances), groups)
        if len(key) > 1:
            self._batches.append(key)
            while len(self._batches) > MAX_BATCHES:
                self._drop_instances(self._batches[0])
        return groups

    def _drop_instances(self, key: tuple) -> None:
        if key in self._batches:
            self._batches.remove(key)
        _, groups = self._instances.pop(key)
        names = {("instances", g.buffer.glo) for g in groups}
        for k in [k for k in self._vaos if len(k) > 3 and k[3] in names]:
            self._vaos.pop(k).release()
        for g in groups:
            g.buffer.release()

    def vao(self, program: moderngl.Program, attributes: tuple[str, ...], layout: str = "smooth",
            instances: InstanceGroup | None = None) -> moderngl.VertexArray:
        key = (program.glo, attributes, layout) + (() if instances is None else (("instances", instances.buffer.glo),))
        vao = self._vaos.get(key)
        if vao is None:
            # The compiler drops inputs a variant never reads (an ambient-only scene
            # reads no normal): bind only what the program has, and upload no more.
            present = [a for a in attributes if a in program and isinstance(program[a], moderngl.Attribute)]
            sources, index_name = LAYOUTS[layout]
            content = [(self.buffer(sources[a]), FORMATS.get(a, "3f"), a) for a in present]
            if instances is not None:
                content.append(instances.content(program))
            index = self.buffer(index_name)
            vao = self.ctx.vertex_array(program, content, index_buffer=index, index_element_size=4)
            self._vaos[key] = vao
        return vao

    def lines_vao(self, program: moderngl.Program, length: float, limit: int | None = None) -> moderngl.VertexArray:
        """Vertex normals as line segments ``length`` long, for the viewer's overlay; at most ``limit``
        of them, a fixed random sample (spread over the surface whatever the file's vertex order)."""
        key = (program.glo, "normal_lines", length, limit)
        vao = self._vaos.get(key)
        if vao is None:
            # One buffer whatever the program: a second program once made a second buffer under the same
            # name, and the first, no longer named, was never released (the soak's buffers grew by it).
            name = f"normal_lines:{length!r}:{limit}"
            buf = self._buffers.get(name)
            if buf is None:
                m = self.mesh
                start, normals = m.positions - self.origin, m.vertex_normals
                if limit is not None and len(start) > limit:
                    keep = np.sort(np.random.default_rng(0).choice(len(start), limit, replace=False))
                    start, normals = start[keep], normals[keep]
                segments = np.stack([start, start + normals * length], axis=1).astype("f4", copy=False)
                buf = self._buffers[name] = self.ctx.buffer(segments.tobytes())
                self.uploads += 1
            vao = self._vaos[key] = self.ctx.vertex_array(program, [(buf, "3f", "a_pos")])
        return vao

    def forget_program(self, glo: int) -> None:
        """Drop the vertex arrays made for the program of GL name ``glo``, which the cache released."""
        for key in [k for k in self._vaos if k[0] == glo]:
            self._vaos.pop(key).release()

    def forget_programs(self) -> None:
        """Drop the vertex arrays bound to programs that a shader reload replaced."""
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()

    def release(self) -> None:
        for obj in (*self._vaos.values(), *self._buffers.values()):
            obj.release()
        for _, groups in self._instances.values():
            for g in groups:
                g.buffer.release()
        self._vaos.clear()
        self._buffers.clear()
        self._instances.clear()
        self._batches.clear()
