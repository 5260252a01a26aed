"""The picture's draw list: the visible objects grouped by program, material and pictures, the opaque and
masked groups first, then the blended objects back to front.
"""

from __future__ import annotations

import numpy as np

from shadeview.core.errors import ShadeviewError
from shadeview.gpu import program_keys, uniforms
from shadeview.gpu.gl_state import GLState
from shadeview.gpu.gpu_mesh import GpuMesh
from shadeview.gpu.programs import ProgramCache
from shadeview.gpu.resources import GpuResources
from shadeview.gpu.shadow_pass import ShadowMaps
from shadeview.gpu.variants import blends, culls_back_faces
from shadeview.model.scene import Object, Scene
from shadeview.model.view import View


class DrawList:
    """Draws a frame's lit objects with one technique; counts what it drew."""

    def __init__(self, programs: ProgramCache, resources: GpuResources, state: GLState, shadow_maps: ShadowMaps):
        self.programs, self.resources, self.state, self.shadow_maps = programs, resources, state, shadow_maps
        self.objects_drawn = 0  # for tests and benchmarks: what the frustum test left
        self.draw_calls = 0  # for tests and benchmarks: the picture's draw calls in the last frame
        self.glass = False  # the last frame drew thin glass (a transmission key)

    def draw(self, scene: Scene, technique, view: View, clamp: bool, flip_y: bool,
             nonfinite: bool = False, mask: dict | None = None) -> None:
        """``mask``: the shadow-mask pass's int uniforms (u_mask_type, u_mask_index): each program's
        shadow_mask variant writes the light's code instead of a colour, every object opaque."""
        eye = np.asarray(scene.camera.eye, dtype=np.float64)
        # Opaque and masked objects grouped by variant, material and texture: each group's uniforms
        # are set once, then each object adds only its offset from the scene's centre.
        groups: dict[tuple, list] = {}
        blended = []
        visible = self.resources.visible(scene, view)
        self.objects_drawn = len(visible)
        for _, obj, gpu in visible:
            key = program_keys.picture(technique, scene, obj, clamp=clamp, flip_y=flip_y, nonfinite=nonfinite,
                                      live=self.programs.live)
            if mask is not None:
                key = program_keys.shadow_mask(key)
            # A technique's own key (the benchmark's twins) need not know the pictures: none are bound then.
            bump = (obj.normal_map, obj.normal_scale) if getattr(key, "normal_map", False) else (None, 1.0)
            glow = obj.emission_map if getattr(key, "emission_map", False) else None
            if obj.instances is not None and not getattr(key, "instanced", False):
                raise ShadeviewError(f"technique {technique.name} draws no instances")
            maps = obj.material_maps if any(getattr(key, bit, False) for bit in (
                "mr_map", "occlusion_map", "transmission_map", "thickness_map")) else None
            group = (key, scene.material_of(obj), obj.texture, bump, glow, maps)
            if (blends(scene.material_of(obj)) or getattr(key, "transmission", False)) and mask is None:
                blended.append((float(np.linalg.norm(obj.extent.center - eye)), group, gpu, obj))
            else:
                groups.setdefault(group, []).append((gpu, obj))
        self.draw_calls = 0
        # Thin glass adds what is behind to a colour already clamped, so the sum may pass 1: a float target
        # clamps it as it is read (FramePass.band), an 8-bit one in the blender.
        self.glass = any(getattr(item[1][0], "transmission", False) for item in blended)
        for group, members in groups.items():
            self._draw_group(technique, scene, view, eye, group, members, mask)
        if blended:
            # Blended objects last, back to front by the distance from the eye to their bounding sphere's
            # centre, depth-tested against the opaque ones but writing no depth; the faces within one
            # object are drawn in their own order, unsorted (README, "Alpha"). Each is drawn alone, never
            # batched with others of its mesh, so that the order holds.
            blended.sort(key=lambda item: -item[0])
            with self.state.blending():
                for _, group, gpu, obj in blended:
                    if getattr(group[0], "transmission", False):  # thin glass: its own blend factors
                        with self.state.transmitting():
                            self._draw_group(technique, scene, view, eye, group, [(gpu, obj)])
                    else:
                        self._draw_group(technique, scene, view, eye, group, [(gpu, obj)])
        self.state.cull(self.state.cull_all)  # the buffers' passes and the overlays draw as the frame does

    def _draw_group(self, technique, scene: Scene, view: View, eye: np.ndarray, group: tuple, members: list,
                    mask: dict | None = None) -> None:
        """Objects that share a variant, material and pictures: the uniforms set once, then each draw's offset."""
        key, material, texture, (normal_map, normal_scale), emission_map, maps = group
        prog = self.programs.get(key)
        shared = {**uniforms.transform(view.mvp), **technique.uniforms(key, scene, view.origin, eye, material)}
        if not technique.strict or mask is not None:  # the mask pass reads one light: the rest is compiled out
            shared = {k: v for k, v in shared.items() if k in prog.uniforms}
        if mask is not None:
            shared.update(mask)
        uniforms.bind_pictures(prog, self.resources, scene, shared, texture, getattr(key, "texture_alpha", False),
                               normal_map, normal_scale, emission_map, maps)
        if uniforms.SHADOW_MAP in prog.uniforms:
            uniforms.bind_shadow_map(prog, self.shadow_maps.atlas, key, shared)
        offset = uniforms.OFFSET in prog.uniforms  # the program moves each object from its centre to the scene's
        self.state.cull(self.state.cull_all or culls_back_faces(material))
        for i, (gpu, batch) in enumerate(batched(members)):
            # The object's centre: its mesh's, or its instances' (their matrices are relative to it).
            origin = batch[0].extent.center
            if offset:
                shared.update(uniforms.offset(origin, view.origin))
            elif np.any(origin != view.origin):
                raise ShadeviewError(f"technique {technique.name} draws a scene of one object only")
            if i == 0:
                prog.set_uniforms(shared)
            elif offset:
                prog.write(uniforms.OFFSET, shared[uniforms.OFFSET])
            self.draw_calls += self.state.draw(prog, gpu, batch, technique.attributes, technique.layout)


def batched(members: list[tuple[GpuMesh, Object]]) -> list[tuple[GpuMesh, list[Object]]]:
    """The objects of one group (one variant, material and set of pictures) as draws: each uninstanced one
    alone, as always; those with instances that share a mesh together, one draw for all their instances
    (so 1,000 objects of one mesh cost what one object of 1,000 instances does), in the order they came."""
    out: list[tuple[GpuMesh, list[Object]]] = []
    shared: dict[int, list[Object]] = {}
    for gpu, obj in members:
        if obj.instances is None:
            out.append((gpu, [obj]))
        elif id(gpu) in shared:
            shared[id(gpu)].append(obj)
        else:
            shared[id(gpu)] = [obj]
            out.append((gpu, shared[id(gpu)]))
    return out
