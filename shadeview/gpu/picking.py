"""The pixel inspector's reads of the GPU: the facet under a pixel (``pick``), from a facet buffer kept while
the view stays, and what an object's pictures give the fragment there (``sampled_inputs``).
"""

from __future__ import annotations

import numpy as np

from shadeview.gpu import program_keys, techniques, uniforms
from shadeview.gpu.extra_passes import ExtraPasses
from shadeview.gpu.gl_state import GLState
from shadeview.gpu.programs import ProgramCache
from shadeview.gpu.resources import GpuResources
from shadeview.gpu.targets import RenderTargets
from shadeview.gpu.variants import culls_back_faces
from shadeview.model.scene import Scene
from shadeview.model.view import view_for


class Picking:
    def __init__(self, ctx, programs: ProgramCache, resources: GpuResources, state: GLState, targets: RenderTargets,
                 passes: ExtraPasses):
        self.ctx, self.programs, self.resources, self.state = ctx, programs, resources, state
        self.targets, self.passes = targets, passes
        self._key: tuple | None = None  # what the "pick" target's facet numbers were drawn for

    def pick(self, scene: Scene, technique, x: int, y: int, w: int, h: int, ortho: bool, cull: bool) -> int:
        key = (w, h, ortho, cull, technique.layout)
        # The scene itself is kept, not its id, which a new scene could take; compared by identity (a scene's
        # equality would compare its arrays).
        drawn = self._key is not None and self._key[0] is scene and self._key[1] == key
        if not drawn or ("pick", w, h) not in self.targets.fbos:
            self.state.frame(flip_y=True, cull=cull)
            self.passes.draw_buffer_pass(scene, technique, view_for(scene, w, h, ortho), "face_id", w, h, {},
                                         ("a_pos",), target="pick")
            self._key = (scene, key)
        raw = self.targets.fbos[("pick", w, h)].read(viewport=(x, y, 1, 1), components=1, dtype="f4")
        return int(np.frombuffer(raw, dtype="f4")[0]) - 1

    def sampled_inputs(self, scene: Scene, point, w: int, h: int, ortho: bool, cull: bool) -> dict | None:
        obj = scene.objects[point.object_index]
        x, y = point.pixel
        view = view_for(scene, w, h, ortho)
        technique = techniques.get("phong")
        key = program_keys.probe(technique, scene, obj, live=self.programs.live)
        material = scene.material_of(obj)
        eye = np.asarray(scene.camera.eye, dtype=np.float64)
        out = {}
        self.state.frame(flip_y=True, cull=cull)
        prog = self.programs.get(key)
        shared = {**uniforms.transform(view.mvp), **technique.uniforms(key, scene, view.origin, eye, material),
                  **uniforms.offset(obj.extent.center, view.origin)}
        shared = {k: v for k, v in shared.items() if k in prog.uniforms}  # the lighting is compiled out
        uniforms.bind_pictures(prog, self.resources, scene, shared, obj.texture, key.texture_alpha, obj.normal_map,
                               obj.normal_scale, obj.emission_map, obj.material_maps)
        fbo = self.targets.get("probe", 2, 2)
        fbo.use()
        x0, y0 = x - x % 2, y - y % 2
        self.ctx.viewport = (-x0, -y0, w, h)
        self.state.cull(cull or culls_back_faces(material))
        gpu = self.resources.mesh(obj.mesh, len(scene.objects))
        for i, name in enumerate(("color", "emission", "normal")):
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            prog.set_uniforms({**shared, **uniforms.probe(i)})
            self.state.draw(prog, gpu, [obj], technique.attributes, technique.layout)
            px = self.targets.read(fbo, 2, 2, 4)[y - y0, x - x0]
            out[name] = px[:3].astype(np.float64) if px[3] > 0 else None
        self.state.cull(self.state.cull_all)
        return None if out["color"] is None else out

    def release(self) -> None:
        self._key = None
