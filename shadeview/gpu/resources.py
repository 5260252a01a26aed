"""What the renderer keeps on the GPU for the scenes it draws: each mesh's buffers and each picture's texture,
least recently used released first, and which objects a view can see.
"""

from __future__ import annotations

import weakref
from collections import OrderedDict

import moderngl
import numpy as np

from shadeview.core import brdf_albedo
from shadeview.geometry.frustum import spheres_visible
from shadeview.gpu.gpu_mesh import GpuMesh
from shadeview.model.mesh import Mesh
from shadeview.model.scene import Object, Scene
from shadeview.model.texture import Texture
from shadeview.model.view import View

MAX_CACHED_MESHES = 8  # meshes whose GPU buffers stay, least recently drawn released first (or a scene's every object)
MAX_CACHED_TEXTURES = 64  # textures on the GPU, least recently used released first (a picture's sRGB and linear count apart)
GL_SRGB8 = 0x8C41  # an sRGB internal format: texels are decoded to linear before filtering
GL_SRGB8_ALPHA8 = 0x8C43  # the same with a linear alpha channel (the opacity of a mask or blend material)


class GpuResources:
    """The mesh and texture caches of one context."""

    def __init__(self, ctx: moderngl.Context, renderer_name: str):
        self.ctx = ctx
        self._renderer_name = renderer_name
        self.meshes: OrderedDict[int, GpuMesh] = OrderedDict()
        self.textures: OrderedDict[tuple, tuple] = OrderedDict()  # (id, sRGB or linear) -> (weakref, texture)

    def mesh(self, mesh: Mesh, keep: int = MAX_CACHED_MESHES) -> GpuMesh:
        gpu = self.meshes.get(id(mesh))
        if gpu is not None and gpu.alive_for(mesh):
            self.meshes.move_to_end(id(mesh))
            return gpu
        if gpu is not None:  # the id was reused by a new object
            gpu.release()
        gpu = self.meshes[id(mesh)] = GpuMesh(self.ctx, mesh)
        while len(self.meshes) > max(keep, MAX_CACHED_MESHES):
            self.meshes.popitem(last=False)[1].release()
        return gpu

    def forget_mesh(self, mesh: Mesh) -> None:
        gpu = self.meshes.pop(id(mesh), None)
        if gpu is not None:
            gpu.release()

    def forget_program(self, glo: int) -> None:
        for gpu in self.meshes.values():
            gpu.forget_program(glo)

    def forget_programs(self) -> None:
        for gpu in self.meshes.values():
            gpu.forget_programs()

    def texture(self, texture: Texture, srgb: bool = True, alpha: bool = False) -> moderngl.Texture:
        """The texture on the GPU, uploaded once each way: mipmapped, trilinear, anisotropic where the GL does it
        right. sRGB (``srgb``) for colours in a colour-managed scene, which the GL decodes before it filters; else
        the texels as stored: a picture in a scene that does not manage colour, or data such as a normal map.
        ``alpha`` adds the picture's alpha channel, as stored (a mask or blend material's opacity, linear)."""
        cache = (id(texture), srgb, alpha)
        entry = self.textures.get(cache)
        if entry is not None and entry[0]() is texture:
            self.textures.move_to_end(cache)
            return entry[1]
        if entry is not None:  # the id was reused by a new texture
            entry[1].release()
        img = texture.image[::-1]  # GL's row 0 is the bottom: v = 0 at the picture's bottom
        if alpha:  # RGBA: an sRGB texture decodes RGB alone, so the alpha stays as stored either way
            img = np.concatenate([img, texture.alpha[::-1, :, None]], axis=2)
        h, w, n = img.shape
        if srgb:
            tex = self.ctx.texture((w, h), n, np.ascontiguousarray(img).tobytes(), alignment=1,
                                   internal_format=GL_SRGB8_ALPHA8 if alpha else GL_SRGB8)
        else:
            # As stored: half floats, because the GL filters 8-bit texels into 8-bit results,
            # and a normal's 1/255 steps, through a sharp highlight, cost several /255 (llvmpipe).
            tex = self.ctx.texture((w, h), n, (img / 255.0).astype("f2").tobytes(), dtype="f2")
        tex.build_mipmaps()
        tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        # llvmpipe's anisotropic filter also blurs a magnified texture, which the
        # GL's rule leaves to the bilinear filter: 0.24 off the exact bilinear
        # value against 0.0012 without (tests/test_colors.py), so not there.
        tex.anisotropy = 1.0 if "llvmpipe" in self._renderer_name else self.ctx.max_anisotropy
        tex.repeat_x = texture.wrap_u == "repeat"  # "mirror" is folded in the shader, onto a clamped texture
        tex.repeat_y = texture.wrap_v == "repeat"
        self.textures[cache] = (weakref.ref(texture), tex)
        while len(self.textures) > MAX_CACHED_TEXTURES:
            self.textures.popitem(last=False)[1][1].release()
        return tex

    def brdf_albedo(self) -> moderngl.Texture:
        """glTF's BRDF's albedo table (core/brdf_albedo.py) as an RGB float texture, x along N·V, uploaded once
        per context; read by texelFetch (brdf_pars.glsl), so it needs no filter."""
        tex = getattr(self, "_brdf_albedo", None)
        if tex is None:
            tab = brdf_albedo.table()
            tex = self._brdf_albedo = self.ctx.texture(
                tab.shape[:2], 3, np.ascontiguousarray(tab.transpose(1, 0, 2), dtype="f4").tobytes(), dtype="f4")
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return tex

    def visible(self, scene: Scene, view: View) -> list[tuple[int, Object, GpuMesh]]:
        """(index, object, GPU mesh) of each object whose bounding sphere the view can see."""
        objects = scene.objects
        if len(objects) == 1:  # nothing to gain: the one object is what the camera frames
            return [(0, objects[0], self.mesh(objects[0].mesh))]
        centers = np.array([o.extent.center for o in objects]) - view.origin  # every instance's sphere within
        seen = spheres_visible(view.mvp, centers, [o.extent.radius for o in objects])
        return [(i, o, self.mesh(o.mesh, len(objects))) for i, o in enumerate(objects) if seen[i]]

    def release(self) -> None:
        for gpu in self.meshes.values():
            gpu.release()
        for _, tex in self.textures.values():
            tex.release()
        self.textures.clear()
        self.meshes.clear()
        if getattr(self, "_brdf_albedo", None) is not None:
            self._brdf_albedo.release()
            self._brdf_albedo = None
