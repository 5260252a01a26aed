"""The GL state a frame's passes share: depth, culling, the front face, blending, and the draw of a batch of
objects, whose mirroring instances turn the front face.
"""

from __future__ import annotations

from contextlib import contextmanager

import moderngl

from shadeview.gpu.gpu_mesh import GpuMesh
from shadeview.model.scene import Object

# Dual-source blending's factors (GL 3.3 core): the fragment's second colour (alpha_frag.glsl's f_opacity).
GL_SRC1_ALPHA, GL_ONE_MINUS_SRC1_ALPHA = 0x8589, 0x88FB
GL_SRC1_COLOR = 0x88F9


class GLState:
    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._front_face = "ccw"  # the frame's front face, which a mirroring group of instances turns
        self.cull_all = False  # the frame's own culling, which a single-sided material adds to per object

    def frame(self, flip_y: bool, cull: bool) -> None:
        """The GL state every pass of a frame starts from."""
        ctx = self.ctx
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.BLEND)
        ctx.wireframe = False
        ctx.depth_func = "<"
        ctx.provoking_vertex = moderngl.LAST_VERTEX_CONVENTION  # flat shading's facet owns its last vertex
        # The Y flip mirrors the winding: culling and gl_FrontFacing (two-sided lighting) both need this.
        ctx.front_face = self._front_face = "cw" if flip_y else "ccw"
        ctx.cull_face = "back"
        self.cull_all = cull
        self.cull(cull)

    def cull(self, on: bool) -> None:
        """Back faces culled or drawn: for the whole frame (``cull``), or for a single-sided material's objects."""
        if on:
            self.ctx.enable(moderngl.CULL_FACE)
        else:
            self.ctx.disable(moderngl.CULL_FACE)

    @contextmanager
    def blending(self):
        """GL state for blended objects, restored afterwards: RGB = src·opacity + dst·(1 − opacity), with the
        opacity as the fragment's second colour (dual-source), and alpha = max(src, dst), so the target's
        alpha stays what it means (1 covered, 0 background, 2 the non-finite flag); no depth writes."""
        ctx = self.ctx
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = (GL_SRC1_ALPHA, GL_ONE_MINUS_SRC1_ALPHA, moderngl.ONE, moderngl.ONE)
        ctx.blend_equation = (moderngl.FUNC_ADD, moderngl.MAX)
        ctx.fbo.depth_mask = False
        try:
            yield
        finally:
            ctx.fbo.depth_mask = True
            ctx.blend_equation = moderngl.FUNC_ADD
            ctx.blend_func = (moderngl.ONE, moderngl.ZERO)  # the GL's defaults
            ctx.disable(moderngl.BLEND)

    @contextmanager
    def transmitting(self):
        """Inside ``blending``, for thin glass (transmission_frag.glsl): RGB = src + dst·src1, the fragment's
        colour already weighted (premultiplied) and its second colour what lets through of what is behind,
        per channel; alpha = max(src, dst) as there. The alpha blend's factors come back afterwards."""
        ctx = self.ctx
        ctx.blend_func = (moderngl.ONE, GL_SRC1_COLOR, moderngl.ONE, moderngl.ONE)
        try:
            yield
        finally:
            ctx.blend_func = (GL_SRC1_ALPHA, GL_ONE_MINUS_SRC1_ALPHA, moderngl.ONE, moderngl.ONE)

    def draw(self, prog, gpu: GpuMesh, batch: list[Object], attributes: tuple[str, ...], layout: str) -> int:
        """Draw the mesh of the objects of ``batch`` (one uninstanced object, or objects with instances that
        share the mesh, placed relative to the first one's centre), once per instance, and return the draw
        calls: one, or one per group of instances (those that mirror are drawn with the front face turned)."""
        if batch[0].instances is None:
            gpu.vao(prog.program, attributes, layout).render(moderngl.TRIANGLES)
            return 1
        groups = gpu.instance_groups(tuple(o.instances for o in batch), batch[0].extent.center)
        for group in groups:
            if group.mirrored:  # its winding is reversed, so what faces the eye winds the other way
                self.ctx.front_face = "ccw" if self._front_face == "cw" else "cw"
            gpu.vao(prog.program, attributes, layout, group).render(moderngl.TRIANGLES, instances=group.count)
            self.ctx.front_face = self._front_face
        return len(groups)
