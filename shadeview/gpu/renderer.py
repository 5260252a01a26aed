"""The renderer: one GL context, cached programs and meshes, exact float frames.

Every front end (command line, viewer, benchmark, tests) draws through
``Renderer``; there is no second render path. It is a facade over its parts,
each a module of its own (README, "How it is built"): the render targets and
bands (``targets``), the mesh and texture caches (``resources``), the GL state
(``gl_state``), a frame's band and its stitching (``frame_pass``), the shadow
pass (``shadow_pass``), the picture's draw list (``draw_list``), the buffers'
and masks' passes (``extra_passes``), the inspector's reads (``picking``) and
the line overlays (``overlays``); every uniform is built in ``uniforms``, every
pass's program chosen in ``program_keys``.
"""

from __future__ import annotations

from contextlib import contextmanager

import moderngl
import numpy as np

from shadeview.core.errors import ShadeviewError
from shadeview.gpu import techniques
from shadeview.gpu.context import GLContext, create_context
from shadeview.gpu.draw_list import DrawList
from shadeview.gpu.extra_passes import ExtraPasses
from shadeview.gpu.frame_pass import Frame, FramePass, stitched
from shadeview.gpu.gl_state import GLState
from shadeview.gpu.gpu_mesh import GpuMesh
from shadeview.gpu.limits import LightLimit
from shadeview.gpu.overlays import Overlays, wire_color
from shadeview.gpu.picking import Picking
from shadeview.gpu.programs import ProgramCache
from shadeview.gpu.resources import MAX_CACHED_MESHES, GpuResources
from shadeview.gpu.shadow_pass import ShadowMaps
from shadeview.gpu.targets import BAND_BYTES, RenderTargets, check_host_memory
from shadeview.model.mesh import Mesh, limit
from shadeview.model.scene import Scene
from shadeview.model.view import view_for

# Re-exported where they always were (the tests and the viewer import them from here).
__all__ = ["Frame", "Renderer", "check_host_memory", "view_for", "wire_color"]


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
        self.max_size = self._gl.max_size
        self._light_limit = LightLimit(self.ctx.info)  # read once: check() makes no GL call
        # Read once, here: samples_for then makes no GL call (the browser's server asks from its event loop).
        name = self._gl.info.get("renderer", "")
        self._resources = GpuResources(self.ctx, name)
        self.programs = ProgramCache(self.ctx, root=shader_root, on_evict=self._resources.forget_program)
        # SHADEVIEW_BAND_BYTES bands smaller frames (the tests: frames small enough to draw whole too).
        self._targets = RenderTargets(self.ctx, name, limit("SHADEVIEW_BAND_BYTES", BAND_BYTES))
        self._state = GLState(self.ctx)
        self._shadows = ShadowMaps(self.ctx, self.programs, self._resources, self._state, self.max_size)
        self._draw_list = DrawList(self.programs, self._resources, self._state, self._shadows)
        self._passes = ExtraPasses(self.ctx, self.programs, self._resources, self._state, self._targets,
                                   self._draw_list)
        self._picking = Picking(self.ctx, self.programs, self._resources, self._state, self._targets, self._passes)
        self._overlays = Overlays(self.ctx, self.programs)
        self._frames = FramePass(self.ctx, self._targets, self._state, self._shadows, self._draw_list, self._passes,
                                 self._frame_size)

    # For tests and benchmarks: what the frustum test left, the picture's draw calls in the last frame, and
    # the shadow views drawn, ever (a camera move draws none).
    objects_drawn = property(lambda self: self._draw_list.objects_drawn)
    draw_calls = property(lambda self: self._draw_list.draw_calls)
    shadow_passes = property(lambda self: self._shadows.passes)
    max_samples = property(lambda self: self._targets.max_samples)

    @property
    def band_bytes(self) -> int:
        return self._targets.band_bytes

    @band_bytes.setter
    def band_bytes(self, value: int) -> None:
        self._targets.band_bytes = value

    # --- public API ----------------------------------------------------------

    def render(self, scene: Scene, shading: str | None = None, *, clamp: bool = True) -> np.ndarray:
        """The colour image as float32 (H, W, 3); linear and in [0, 1] unless clamp=False."""
        return self.render_frame(scene, shading, clamp=clamp).color

    def render_image(self, scene: Scene, shading: str | None = None, *, cull: bool = False) -> np.ndarray:
        """The picture as an 8-bit file holds it: uint8 (H, W, 3), sRGB-encoded if the scene asks.

        Drawn into an 8-bit target and read back as bytes, which is faster than
        the float path; it equals ``to_uint8(render(...))`` but where a value
        lies exactly half-way between two steps (the GL may round either way).
        """
        return self.render_frame(scene, shading, cull=cull, uint8=True).color

    def render_frame(self, scene: Scene, shading: str | None = None, *, clamp: bool = True,
                     mask: bool = False, depth: bool = False, normal: bool = False, cull: bool = False,
                     nonfinite: bool = False, face: bool = False, uint8: bool = False, shadow: bool = False) -> Frame:
        """Colour plus, on request, the coverage mask, depth and normal buffers.

        ``cull`` drops back faces; only safe for closed meshes (``Mesh.is_closed``).
        ``nonfinite`` flags pixels whose intensity was NaN or Inf before the clamp
        hid it (a separate variant; the tests' finiteness check). ``face`` gives
        the facet each pixel shows (at most 2^24 facets). ``shadow``: per light with cast shadows, where it
        reaches the surface (``Frame.shadow``, README "Shadows"). ``uint8`` draws the
        colour into an 8-bit target and returns it as uint8 (see ``render_image``).
        """
        technique = self._checked_technique(scene, shading)
        if uint8 and (not clamp or nonfinite):
            raise ShadeviewError("the 8-bit path holds clamped colour only: no clamp=False or nonfinite flag")
        w, h = self._frame_size(scene)
        if face and scene.n_faces >= 2**24:
            raise ShadeviewError("face indices are exact only below 2^24 facets")
        wants = dict(clamp=clamp, mask=mask, depth=depth, normal=normal, cull=cull, nonfinite=nonfinite, face=face,
                     uint8=uint8, shadow=shadow)
        bands = self.bands(w, h, self.samples_for(scene))
        if len(bands) == 1:
            return self._render_band(scene, technique, w, h, 0, h, **wants)
        check_host_memory(w, h, **wants)
        return stitched(((y0, self._render_band(scene, technique, w, h, y0, rows, **wants)) for y0, rows in bands), w, h)

    def render_bands(self, scene: Scene, shading: str | None = None, *, uint8: bool = False, clamp: bool = True):
        """The colour frame as (first row, rows) bands, top first, for a writer that streams them: the host
        holds one band at a time, however large the frame (up to the GL's size limit)."""
        technique = self._checked_technique(scene, shading)
        w, h = self._frame_size(scene)
        for y0, rows in self.bands(w, h, self.samples_for(scene)):
            yield y0, self._render_band(scene, technique, w, h, y0, rows, clamp=clamp, uint8=uint8).color

    def bands(self, w: int, h: int, samples: int = 1) -> list[tuple[int, int]]:
        """(first row, rows) of each band a w × h frame is drawn in: one band unless its targets pass
        ``band_bytes``. With MSAA the multisample target (``samples`` times the bytes) sits beside the
        single-sample one it is resolved into."""
        return self._targets.bands(w, h, samples)

    def samples_for(self, scene: Scene) -> int:
        """The MSAA samples the scene's picture is drawn with: ``render.samples``, else 1 on a software
        rasterizer and 4 on a GPU; never more than this GL has (llvmpipe: 4)."""
        return self._targets.samples_for(scene)

    def draw(self, scene: Scene, shading: str | None, framebuffer: moderngl.Framebuffer,
             viewport: tuple[int, int, int, int], *, cull: bool = False, wireframe: bool = False,
             normals: float = 0.0, max_normals: int | None = None, ortho: bool = False,
             lines: tuple = ()) -> None:
        """Draw into someone else's framebuffer (a window's), bottom-up, with no readback.

        This is the same drawing as ``render_frame``'s; only the target and the
        Y orientation differ. ``wireframe`` overlays the edges in a colour that
        stands out from the background; ``normals`` > 0 draws vertex normals as
        lines that long (in scene units), at most ``max_normals`` of them.
        ``ortho`` projects orthographically. ``lines`` are extra overlays, each
        ``(segments, rgb, on_top)`` with segments an (N, 2, 3) array of world
        points; ``on_top`` ones ignore depth and are not clipped by near/far.
        """
        technique = self._checked_technique(scene, shading)
        x, y, w, h = viewport
        view = view_for(scene, w, h, ortho)
        with self.current():
            framebuffer.use()
            self.ctx.viewport = viewport
            if wireframe:  # push the fill back so its edges never tie with the lines drawn on it
                self.ctx.polygon_offset = (1.0, 1.0)
            self._frames.draw(scene, technique, view, clamp=True, flip_y=False, cull=cull, panel=viewport)
            self.ctx.polygon_offset = (0.0, 0.0)
            # The overlays see the objects as one surface, kept beside them. Looked up before they were drawn,
            # a scene of more objects than the cache keeps evicted it while they were, and its lines went into
            # a released mesh's new buffers, which nothing released again (the soak's GL buffers grew by them).
            gpu = self._resources.mesh(scene.merged_mesh, len(scene.objects) + 1)
            if wireframe:
                self._overlays.lines(scene, gpu, view, "edges", wire_color(scene.render.background))
            if normals > 0:
                self._overlays.lines(scene, gpu, view, ("normals", normals, max_normals), (0.2, 0.9, 0.3))
            for segments, color, on_top in lines:
                self._overlays.lines(scene, gpu, view, ("world", segments, on_top), color)

    def draw_screen_lines(self, scene: Scene, framebuffer: moderngl.Framebuffer, viewport: tuple[int, int, int, int],
                          segments: np.ndarray, color) -> None:
        """Lines given in the viewport's normalised coordinates, x and y in [-1, 1] (an axes gizmo)."""
        with self.current():
            framebuffer.use()
            self.ctx.viewport = viewport
            self._overlays.screen_lines(scene, segments, color)

    # --- the pixel inspector's pick ---------------------------------------------

    def pick(self, scene: Scene, x: int, y: int, shading: str | None = None, *, size: tuple[int, int] | None = None,
             ortho: bool = False, cull: bool = False) -> int:
        """The scene's facet number at pixel (x, y) of a frame of ``size`` (default the frame's), row 0 at the
        top; -1 off the surface. The facet buffer is drawn once per scene, size and projection, and kept on the
        GPU: each pick reads back one pixel, not the frame, so a cursor moving over a still view costs a
        read of 4 bytes (README, "Pixel inspector")."""
        technique = self._checked_technique(scene, shading)
        w, h = size or self._frame_size(scene)
        if not (0 <= x < w and 0 <= y < h):
            return -1
        if scene.n_faces >= 2**24:
            raise ShadeviewError("face indices are exact only below 2^24 facets")
        with self.current():
            return self._picking.pick(scene, technique, x, y, w, h, ortho, cull)

    def surface_at(self, scene: Scene, x: int, y: int, shading: str | None = None, *,
                   size: tuple[int, int] | None = None, ortho: bool = False, cull: bool = False):
        """The ``SurfacePoint`` under pixel (x, y)'s centre (``pick`` and the exact ray–facet point), or None."""
        from shadeview.model.surface_point import surface_point

        face = self.pick(scene, x, y, shading, size=size, ortho=ortho, cull=cull)
        if face < 0:
            return None
        w, h = size or self._frame_size(scene)
        return surface_point(scene, view_for(scene, w, h, ortho), w, h, x, y, face)

    def sampled_inputs(self, scene: Scene, point, *, size: tuple[int, int] | None = None, ortho: bool = False,
                       cull: bool = False) -> dict[str, np.ndarray] | None:
        """What the picked object's pictures give the fragment at ``point``'s pixel, as the GL filtered them:
        {"color": C, "emission": E, "normal": the normal map's bent normal}, float32; None for an object with
        no picture. The object is drawn alone into a 2 × 2 target whose quad is the frame's (x and y rounded
        down to even), so the texture derivatives, and with them the mip level, are the frame's."""
        obj = scene.objects[point.object_index]
        if obj.texture is None and obj.normal_map is None and obj.emission_map is None:
            return None
        w, h = size or self._frame_size(scene)
        with self.current():
            return self._picking.sampled_inputs(scene, point, w, h, ortho, cull)

    # --- a target of its own for draw() (the browser's frames with overlays) ---

    def offscreen(self, w: int, h: int, samples: int = 1) -> moderngl.Framebuffer:
        """An RGBA8 target with a depth buffer for ``draw``, made and kept as the renderer's own targets
        are: one size at a time (asking for another releases it), apart from ``render``'s, and freed by
        ``release_offscreen`` or ``close``. ``samples`` > 1 makes it multisample (one per count), for
        ``resolve`` onto a window's framebuffer, whose own samples were fixed when it was made."""
        with self.current():
            return self._targets.offscreen(w, h, samples)

    def resolve(self, source: moderngl.Framebuffer, target: moderngl.Framebuffer) -> None:
        """``source`` (a multisample ``offscreen``) onto ``target`` of the same size (a window's), each pixel
        the mean of its samples."""
        with self.current():
            self._targets.resolve(source, target)

    def release_offscreen(self) -> None:
        """Free the ``offscreen`` target now, if there is one; the next call makes a new one."""
        if not any(k[0].endswith("offscreen") for k in self._targets.fbos):
            return
        with self.current():
            self._targets.release_offscreen()

    # --- GPU resources, programs, lifetime -------------------------------------

    def gpu_mesh(self, mesh: Mesh, keep: int = MAX_CACHED_MESHES) -> GpuMesh:
        """The mesh's GPU buffers, cached; ``keep`` meshes stay (a scene's every object, at least).

        Public so that a caller can see what was uploaded (``GpuMesh.uploads``, ``uploaded``)."""
        return self._resources.mesh(mesh, keep)

    def forget_mesh(self, mesh: Mesh) -> None:
        """Release the mesh's GPU buffers now; the next draw uploads them again (the benchmark's re-upload twin)."""
        with self.current():
            self._resources.forget_mesh(mesh)

    def reload_shaders(self) -> int:
        """Recompile every cached program from the files on disk; see ProgramCache.reload."""
        with self.current():
            count = self.programs.reload()
            self._resources.forget_programs()
        return count

    def close(self) -> None:
        if self._gl is None:
            return
        with self.current():
            self._resources.release()
            self._targets.release()
            self._shadows.release()
            self._picking.release()
            self.programs.clear()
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

    def check(self, scene: Scene) -> None:
        """Refuse, in one line naming the limit, a scene whose lights no program of this GL can hold
        (``gpu.limits``): before any compile, and without a GL call (a server asks from its event loop)."""
        self._light_limit.check(scene)

    @property
    def info(self) -> dict[str, str]:
        return {"backend": self.backend, **self._gl.info}

    # --- one frame -----------------------------------------------------------

    def _checked_technique(self, scene: Scene, shading: str | None):
        """The technique that draws ``scene`` (``shading``, else the scene's own), looked up once per frame and
        passed down; first the renderer must be open and ``scene`` a Scene."""
        if self._gl is None:
            raise ShadeviewError("the renderer is closed")
        if not isinstance(scene, Scene):
            raise ShadeviewError(f"expected a shadeview.Scene, got {type(scene).__name__}")
        shading = shading or scene.render.shading
        technique = techniques.get(shading)
        if technique is None:
            raise ShadeviewError(f"unknown shading {shading!r}; expected one of {', '.join(techniques.names())}")
        self.check(scene)
        return technique

    def _render_band(self, scene: Scene, technique, w: int, h: int, y0: int, rows: int, **wants) -> Frame:
        with self.current():
            return self._frames.band(scene, technique, w, h, y0, rows, **wants)

    def _frame_size(self, scene: Scene) -> tuple[int, int]:
        w = self.size[0] or scene.render.width
        h = self.size[1] or scene.render.height
        if max(w, h) > self.max_size:
            raise ShadeviewError(f"size {w}x{h} exceeds this GL's maximum of {self.max_size} pixels a side")
        return w, h
