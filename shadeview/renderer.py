"""The renderer: one GL context, cached programs and meshes, exact float frames.

Every front end (command line, viewer, benchmark, tests) draws through
``Renderer``; there is no second render path.
"""

from __future__ import annotations

from collections import OrderedDict
from contextlib import contextmanager
from dataclasses import dataclass

import moderngl
import numpy as np

from .camera import fit_near_far, frame_sphere, look_at, perspective
from .context import GLContext, create_context
from .errors import ShadeviewError
from .gpu_mesh import GpuMesh
from .mesh import Mesh
from .programs import ProgramCache
from .scene import SHADINGS, Scene
from .variants import key_for, light_uniforms

MAX_CACHED_MESHES = 8


@dataclass
class Frame:
    """What one render returns. Row 0 is the top of the picture."""

    color: np.ndarray  # (H, W, 3) float32, C-contiguous, linear unless the scene asks for sRGB
    mask: np.ndarray | None = None  # (H, W) bool: pixels the mesh covers
    depth: np.ndarray | None = None  # (H, W) float32 eye-space depth, 0 off the mesh
    normal: np.ndarray | None = None  # (H, W, 3) float32 unit world normal, 0 off the mesh
    nonfinite: np.ndarray | None = None  # (H, W) bool: the unclamped intensity was NaN or Inf there
    face: np.ndarray | None = None  # (H, W) int32 index into mesh.faces of the facet drawn, -1 off the mesh


@dataclass(frozen=True)
class View:
    """Float64 matrices of one frame, with positions relative to ``origin``."""

    origin: np.ndarray
    view: np.ndarray  # world-relative -> eye
    projection: np.ndarray
    near: float
    far: float

    @property
    def mvp(self) -> np.ndarray:
        return self.projection @ self.view

    @property
    def world_view(self) -> np.ndarray:
        """The world-to-eye matrix for absolute world coordinates."""
        t = np.eye(4)
        t[:3, 3] = -self.origin
        return self.view @ t


def view_for(scene: Scene, width: int, height: int) -> View:
    """The camera of ``scene`` as float64 matrices, near/far fitted when not given."""
    cam = scene.camera
    origin = scene.mesh.center
    eye = np.subtract(cam.eye, origin)
    if cam.framing:  # the default camera: keep its direction, fit its distance to this frame's aspect
        eye = frame_sphere(np.subtract(cam.target, origin), scene.mesh.radius, cam.fov, width / height,
                           eye - np.subtract(cam.target, origin))
    view = look_at(eye, np.subtract(cam.target, origin), cam.up)
    near, far = fit_near_far(view, np.zeros(3), scene.mesh.radius)
    if cam.near is not None and cam.far is None:
        far = max(far, cam.near * 1.0001)
    if cam.far is not None and cam.near is None:
        near = min(near, cam.far * 0.5)
    near = cam.near if cam.near is not None else near
    far = cam.far if cam.far is not None else far
    return View(origin, view, perspective(cam.fov, width / height, near, far), near, far)


class Renderer:
    """Headless renderer. ``width``/``height`` of None follow each scene's own size."""

    def __init__(self, width: int | None = None, height: int | None = None, backend: str = "auto", *,
                 context: GLContext | None = None, shader_root=None, **context_args):
        """``context`` draws into an existing context (the viewer's window) instead of making one;
        ``shader_root`` reads the GLSL from another folder (live editing, tests)."""
        for name, value in (("width", width), ("height", height)):
            if value is not None and (not isinstance(value, int) or isinstance(value, bool) or value < 1):
                raise ShadeviewError(f"{name} must be a positive integer, got {value!r}")
        self._owns_context = context is None
        self._gl = context if context is not None else create_context(backend, **context_args)
        self.ctx: moderngl.Context = self._gl.ctx
        self.backend = self._gl.backend
        self.size = (width, height)
        self.programs = ProgramCache(self.ctx, root=shader_root, on_evict=self._forget_program)
        self._meshes: OrderedDict[int, GpuMesh] = OrderedDict()
        self._targets: dict[tuple, moderngl.Framebuffer] = {}
        self.max_size = self._gl.max_size

    # --- public API ----------------------------------------------------------

    def render(self, scene: Scene, shading: str | None = None, *, clamp: bool = True) -> np.ndarray:
        """The colour image as float32 (H, W, 3); linear and in [0, 1] unless clamp=False."""
        return self.render_frame(scene, shading, clamp=clamp).color

    def render_frame(self, scene: Scene, shading: str | None = None, *, clamp: bool = True,
                     mask: bool = False, depth: bool = False, normal: bool = False, cull: bool = False,
                     nonfinite: bool = False, face: bool = False) -> Frame:
        """Colour plus, on request, the coverage mask, depth and normal buffers.

        ``cull`` drops back faces; only safe for closed meshes (``Mesh.is_closed``).
        ``nonfinite`` flags pixels whose intensity was NaN or Inf before the clamp
        hid it (a separate variant; the tests' finiteness check). ``face`` gives
        the facet each pixel shows (at most 2^24 facets).
        """
        shading = self._check_shading(scene, shading)
        w, h = self._frame_size(scene)
        view = view_for(scene, w, h)
        with self.current():
            gpu = self._gpu_mesh(scene.mesh)
            fbo = self._target("color", w, h)
            fbo.use()
            self._draw(scene, shading, gpu, view, clamp=clamp, flip_y=True, cull=cull, nonfinite=nonfinite)
            if mask or nonfinite:  # one read of all four channels: alpha is the coverage (and the flag)
                rgba = self._read(fbo, w, h, 4)
                frame = Frame(np.ascontiguousarray(rgba[..., :3]), mask=rgba[..., 3] > 0.5)
                if nonfinite:
                    frame.nonfinite = rgba[..., 3] > 1.5
            else:
                frame = Frame(self._read(fbo, w, h, 3))
            if depth or normal:
                buf = self._draw_buffers(scene, shading, gpu, view, w, h)
                covered = buf[..., 3] > 0.0
                if depth:
                    frame.depth = np.where(covered, buf[..., 3], 0.0).astype("f4")
                if normal:
                    frame.normal = np.where(covered[..., None], buf[..., :3], 0.0).astype("f4")
            if face:
                if scene.mesh.n_faces >= 2**24:
                    raise ShadeviewError("face indices are exact only below 2^24 facets")
                frame.face = self._draw_face_ids(scene, shading, gpu, view, w, h)
        return frame

    def draw(self, scene: Scene, shading: str | None, framebuffer: moderngl.Framebuffer,
             viewport: tuple[int, int, int, int], *, cull: bool = False, wireframe: bool = False,
             normals: float = 0.0) -> None:
        """Draw into someone else's framebuffer (a window's), bottom-up, with no readback.

        This is the same drawing as ``render_frame``'s; only the target and the
        Y orientation differ. ``wireframe`` overlays the edges; ``normals`` > 0
        draws each vertex normal as a line that long (in scene units).
        """
        shading = self._check_shading(scene, shading)
        x, y, w, h = viewport
        view = view_for(scene, w, h)
        with self.current():
            gpu = self._gpu_mesh(scene.mesh)
            framebuffer.use()
            self.ctx.viewport = viewport
            self._draw(scene, shading, gpu, view, clamp=True, flip_y=False, cull=cull, panel=viewport)
            if wireframe:
                self._draw_lines(scene, gpu, view, "edges", (0.05, 0.05, 0.05))
            if normals > 0:
                self._draw_lines(scene, gpu, view, ("normals", normals), (0.2, 0.9, 0.3))

    def _forget_program(self, glo: int) -> None:
        for gpu in self._meshes.values():
            gpu.forget_program(glo)

    def reload_shaders(self) -> int:
        """Recompile every cached program from the files on disk; see ProgramCache.reload."""
        with self.current():
            count = self.programs.reload()
            for gpu in self._meshes.values():
                gpu.forget_programs()
        return count

    def close(self) -> None:
        if self._gl is None:
            return
        with self.current():
            for gpu in self._meshes.values():
                gpu.release()
            for fbo in self._targets.values():
                _release_fbo(fbo)
            self.programs.clear()
        self._meshes.clear()
        self._targets.clear()
        if self._owns_context:
            self._gl.release()
        self._gl = None

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @contextmanager
    def current(self):
        """Make this renderer's context current for a block of GL calls.

        It stays current afterwards on purpose: moderngl's exit makes *no*
        context current, which would break any enclosing block, ours or a caller's.
        """
        self._gl.make_current()
        yield self.ctx

    @property
    def info(self) -> dict[str, str]:
        return {"backend": self.backend, **self._gl.info}

    # --- frame pieces --------------------------------------------------------

    def _check_shading(self, scene: Scene, shading: str | None) -> str:
        if self._gl is None:
            raise ShadeviewError("the renderer is closed")
        if not isinstance(scene, Scene):
            raise ShadeviewError(f"expected a shadeview.Scene, got {type(scene).__name__}")
        shading = shading or scene.render.shading
        if shading not in SHADINGS:
            raise ShadeviewError(f"unknown shading {shading!r}; expected one of {', '.join(SHADINGS)}")
        return shading

    def _frame_size(self, scene: Scene) -> tuple[int, int]:
        w = self.size[0] or scene.render.width
        h = self.size[1] or scene.render.height
        if max(w, h) > self.max_size:
            raise ShadeviewError(f"size {w}x{h} exceeds this GL's maximum of {self.max_size} pixels a side")
        return w, h

    def _draw(self, scene: Scene, shading: str, gpu: GpuMesh, view: View, *, clamp: bool, flip_y: bool,
              cull: bool, panel: tuple[int, int, int, int] | None = None, nonfinite: bool = False) -> None:
        ctx = self.ctx
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.BLEND)
        ctx.wireframe = False
        ctx.depth_func = "<"
        ctx.provoking_vertex = moderngl.LAST_VERTEX_CONVENTION  # flat shading's facet owns its last vertex
        # The Y flip mirrors the winding: culling and gl_FrontFacing (two-sided lighting) both need this.
        ctx.front_face = "cw" if flip_y else "ccw"
        if cull:
            ctx.enable(moderngl.CULL_FACE)
            ctx.cull_face = "back"
        else:
            ctx.disable(moderngl.CULL_FACE)
        bg = np.asarray(scene.render.background, dtype=np.float64)
        if clamp:  # the background obeys the same single clamp as the shaded pixels
            bg = np.clip(bg, 0.0, 1.0)
            if scene.render.srgb:
                bg = _srgb(bg)
        ctx.clear(*bg, 0.0, depth=1.0, viewport=panel)  # a panel clears only itself
        self._draw_shaded(scene, shading, gpu, view, clamp, flip_y, nonfinite)

    def _gpu_mesh(self, mesh: Mesh) -> GpuMesh:
        gpu = self._meshes.get(id(mesh))
        if gpu is not None and gpu.alive_for(mesh):
            self._meshes.move_to_end(id(mesh))
            return gpu
        if gpu is not None:  # the id was reused by a new object
            gpu.release()
        gpu = self._meshes[id(mesh)] = GpuMesh(self.ctx, mesh)
        while len(self._meshes) > MAX_CACHED_MESHES:
            self._meshes.popitem(last=False)[1].release()
        return gpu

    def _target(self, kind: str, w: int, h: int) -> moderngl.Framebuffer:
        # RGBA32F: exact float output, HDR values when unclamped, alpha = coverage.
        fbo = self._targets.get((kind, w, h))
        if fbo is None:
            color = self.ctx.renderbuffer((w, h), 4, dtype="f4")
            fbo = self.ctx.framebuffer([color], self.ctx.depth_renderbuffer((w, h)))
            # Bind the new target before deleting the old: moderngl re-binds the
            # previous framebuffer after creating one, and a deleted name is an error.
            fbo.use()
            for key in [k for k in self._targets if k[0] == kind]:
                _release_fbo(self._targets.pop(key))
            self._targets[(kind, w, h)] = fbo
        return fbo

    def _draw_shaded(self, scene: Scene, shading: str, gpu: GpuMesh, view: View, clamp: bool, flip_y: bool,
                     nonfinite: bool = False) -> None:
        eye = np.asarray(scene.camera.eye, dtype=np.float64)
        mvp = {"u_mvp": view.mvp.T}
        prog = self.programs.get(key_for(scene, shading, clamp=clamp, flip_y=flip_y, nonfinite_flag=nonfinite))
        prog.set_uniforms({**mvp, **light_uniforms(prog.key, scene, gpu.origin, eye)})
        if shading == "flat":
            gpu.vao(prog.program, ("a_pos", "a_centroid", "a_face_normal"), "flat").render(moderngl.TRIANGLES)
        else:
            gpu.vao(prog.program, ("a_pos", "a_normal")).render(moderngl.TRIANGLES)

    def _draw_lines(self, scene: Scene, gpu: GpuMesh, view: View, lines, color) -> None:
        """Unlit line overlays on the shaded mesh: its edges, or its vertex normals."""
        prog = self.programs.get(key_for(scene, "unlit", flip_y=False))
        prog.set_uniforms({"u_mvp": view.mvp.T, "u_color": np.asarray(color)})
        self.ctx.depth_func = "<="
        if lines == "edges":
            self.ctx.wireframe = True
            gpu.vao(prog.program, ("a_pos",)).render(moderngl.TRIANGLES)
            self.ctx.wireframe = False
        else:
            gpu.lines_vao(prog.program, lines[1]).render(moderngl.LINES)

    def _draw_buffers(self, scene: Scene, shading: str, gpu: GpuMesh, view: View, w: int, h: int) -> np.ndarray:
        fbo = self._target("buffers", w, h)
        fbo.use()
        self.ctx.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        flat = shading == "flat"
        prog = self.programs.get(key_for(scene, "buffers", face_normals=flat))
        prog.set_uniforms({"u_mvp": view.mvp.T, "u_view_z": view.view[2]})
        gpu.vao(prog.program, ("a_pos", "a_normal"), "flat" if flat else "smooth").render(moderngl.TRIANGLES)
        return self._read(fbo, w, h, 4)

    def _draw_face_ids(self, scene: Scene, shading: str, gpu: GpuMesh, view: View, w: int, h: int) -> np.ndarray:
        fbo = self._target("face_id", w, h)
        fbo.use()
        self.ctx.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        flat = shading == "flat"
        prog = self.programs.get(key_for(scene, "face_id", face_normals=flat))
        prog.set_uniforms({"u_mvp": view.mvp.T})  # the depth varying is dead here, and so is u_view_z
        # Both layouts list facet f as triangle f, so gl_PrimitiveID is the facet's index.
        gpu.vao(prog.program, ("a_pos",), "flat" if flat else "smooth").render(moderngl.TRIANGLES)
        return self._read(fbo, w, h, 1)[..., 0].astype(np.int32) - 1

    def _read(self, fbo: moderngl.Framebuffer, w: int, h: int, components: int) -> np.ndarray:
        out = np.empty((h, w, components), dtype="f4")
        fbo.read_into(out, components=components, dtype="f4")
        return out


def _release_fbo(fbo: moderngl.Framebuffer) -> None:
    for att in (*fbo.color_attachments, fbo.depth_attachment):
        att.release()
    fbo.release()


def _srgb(c: np.ndarray) -> np.ndarray:
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(c, 1 / 2.4) - 0.055)
