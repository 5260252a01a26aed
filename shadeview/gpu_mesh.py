"""A mesh's GPU buffers, uploaded once and only as the shading model needs them.

Flat shading uses positions, indices and one (centroid, normal) record per
facet; Gouraud and Phong add vertex normals. Positions are sent relative to
the mesh centre, converted from float64 once.
"""

from __future__ import annotations

import math
import weakref

import moderngl
import numpy as np

from .mesh import Mesh

FACE_TEXTURE_WIDTH = 2048  # facets per row of the per-facet textures


class GpuMesh:
    def __init__(self, ctx: moderngl.Context, mesh: Mesh):
        self.ctx = ctx
        self._mesh = weakref.ref(mesh)
        self.n_faces = mesh.n_faces
        self.origin = mesh.center.copy()
        self._buffers: dict[str, moderngl.Buffer] = {}
        self._textures: dict[str, moderngl.Texture] = {}
        self._vaos: dict[tuple, moderngl.VertexArray] = {}
        self.uploads = 0  # for tests: bytes objects sent to the GPU
        self.face_state: bytes | None = None  # uniforms of the last per-facet pass

    def alive_for(self, mesh: Mesh) -> bool:
        return self._mesh() is mesh

    @property
    def mesh(self) -> Mesh:
        m = self._mesh()
        assert m is not None, "GpuMesh outlived its Mesh"
        return m

    def buffer(self, name: str) -> moderngl.Buffer:
        buf = self._buffers.get(name)
        if buf is None:
            buf = self._buffers[name] = self.ctx.buffer(self._host_data(name))
            self.uploads += 1
        return buf

    def _host_data(self, name: str) -> bytes:
        m = self.mesh
        if name == "positions":
            return (m.positions - self.origin).astype("f4").tobytes()
        if name == "normals":
            return m.vertex_normals.astype("f4").tobytes()
        if name == "indices":
            return m.faces.astype("u4").tobytes()
        if name == "faces":
            centroids = m.positions[m.faces].mean(axis=1) - self.origin
            return np.hstack([centroids, m.face_normals]).astype("f4").tobytes()
        if name == "face_feedback":  # transform-feedback target, padded to whole texture rows
            return bytes(self.face_texture_size[0] * self.face_texture_size[1] * 12)
        raise KeyError(name)

    @property
    def face_texture_size(self) -> tuple[int, int]:
        w = min(self.n_faces, FACE_TEXTURE_WIDTH)
        return w, math.ceil(self.n_faces / w)

    def face_texture(self, name: str) -> moderngl.Texture:
        """A float RGB texture with one texel per facet, row by row."""
        tex = self._textures.get(name)
        if tex is None:
            if name == "face_normal":
                w, h = self.face_texture_size
                data = np.zeros((w * h, 3), "f4")
                data[: self.n_faces] = self.mesh.face_normals
                tex = self.ctx.texture((w, h), 3, data.tobytes(), dtype="f4")
                self.uploads += 1
            else:
                tex = self.ctx.texture(self.face_texture_size, 3, dtype="f4")
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._textures[name] = tex
        return tex

    def vao(self, program: moderngl.Program, attributes: tuple[str, ...], indexed: bool = True) -> moderngl.VertexArray:
        key = (program.glo, attributes, indexed)
        vao = self._vaos.get(key)
        if vao is None:
            # The compiler drops inputs a variant never reads (an ambient-only scene
            # reads no normal): bind only what the program has, and upload no more.
            present = [a for a in attributes if a in program and isinstance(program[a], moderngl.Attribute)]
            if attributes == ("a_centroid", "a_face_normal"):
                fmt = " ".join("3f" if a in present else "3x4" for a in attributes)
                content = [(self.buffer("faces"), fmt, *present)] if present else []
            else:
                layout = {"a_pos": "positions", "a_normal": "normals"}
                content = [(self.buffer(layout[a]), "3f", a) for a in present]
            index = self.buffer("indices") if indexed else None
            vao = self.ctx.vertex_array(program, content, index_buffer=index, index_element_size=4)
            self._vaos[key] = vao
        return vao

    def lines_vao(self, program: moderngl.Program, length: float) -> moderngl.VertexArray:
        """Vertex normals as line segments ``length`` long, for the viewer's overlay."""
        key = (program.glo, "normal_lines", length)
        vao = self._vaos.get(key)
        if vao is None:
            m = self.mesh
            start = m.positions - self.origin
            segments = np.stack([start, start + m.vertex_normals * length], axis=1).astype("f4")
            name = f"normal_lines:{length!r}"
            self._buffers[name] = self.ctx.buffer(segments.tobytes())
            self.uploads += 1
            vao = self._vaos[key] = self.ctx.vertex_array(program, [(self._buffers[name], "3f", "a_pos")])
        return vao

    def forget_programs(self) -> None:
        """Drop the vertex arrays bound to programs that a shader reload replaced."""
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()

    def release(self) -> None:
        for obj in (*self._vaos.values(), *self._buffers.values(), *self._textures.values()):
            obj.release()
        self._vaos.clear()
        self._buffers.clear()
        self._textures.clear()
