"""One frame of the picture and its extra outputs, as the renderer draws it into its own targets: a band's
colour (single-sample, or multisample and resolved), its mask and non-finite flag, and the passes beside it;
the bands of a frame too large for one stitched into the whole frame.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import moderngl
import numpy as np

from shadeview.core import srgb
from shadeview.gpu import shadows
from shadeview.gpu.draw_list import DrawList
from shadeview.gpu.extra_passes import ExtraPasses
from shadeview.gpu.gl_state import GLState
from shadeview.gpu.shadow_pass import ShadowMaps
from shadeview.gpu.targets import RenderTargets
from shadeview.model.scene import Scene
from shadeview.model.view import View, view_for


@dataclass
class Frame:
    """What one render returns. Row 0 is the top of the picture."""

    color: np.ndarray  # (H, W, 3) float32 (uint8 from the 8-bit path), C-contiguous, linear unless the scene asks for sRGB
    mask: np.ndarray | None = None  # (H, W) bool: pixels the mesh covers
    depth: np.ndarray | None = None  # (H, W) float32 eye-space depth, 0 off the mesh
    normal: np.ndarray | None = None  # (H, W, 3) float32 unit world normal, 0 off the mesh
    nonfinite: np.ndarray | None = None  # (H, W) bool: the unclamped intensity was NaN or Inf there
    face: np.ndarray | None = None  # (H, W) int32 index into mesh.faces of the facet drawn, -1 off the mesh
    # Per light with cast shadows, by its index in scene.lights: (H, W) int8, 0 the light reaches the pixel's
    # point, 1 attached shadow (N·L <= 0), 2 cast shadow, 3 outside a spot's cone; -1 off the mesh.
    shadow: dict | None = None



class FramePass:
    """Draws a frame's picture, and on request its buffers, into the renderer's targets, band by band."""

    def __init__(self, ctx: moderngl.Context, targets: RenderTargets, state: GLState, shadow_maps: ShadowMaps,
                 draw_list: DrawList, passes: ExtraPasses, frame_size):
        self.ctx, self.targets, self.state, self.shadow_maps = ctx, targets, state, shadow_maps
        self.draw_list, self.passes = draw_list, passes
        self.frame_size = frame_size  # (scene) -> (w, h): the whole frame's, which sizes the shadow maps' tiles

    def band(self, scene: Scene, technique, w: int, h: int, y0: int, rows: int, *, clamp: bool,
             mask: bool = False, depth: bool = False, normal: bool = False, cull: bool = False,
             nonfinite: bool = False, face: bool = False, uint8: bool = False, shadow: bool = False) -> Frame:
        """Rows y0 … y0 + rows of the w × h frame (all of it when y0 = 0 and rows = h), into targets that size."""
        view = view_for(scene, w, h)
        targets = self.targets
        # Flipped (flip_y), the target's row r is the picture's row r: the band's rows sit at the bottom of
        # a viewport of the whole frame moved down by y0, so every pixel keeps its place in the projection.
        targets.band_viewport = None if rows == h else (0, -y0, w, h)
        try:
            fbo = targets.get("color8" if uint8 else "color", w, rows)
            samples = targets.samples_for(scene)
            if samples == 1 or mask or nonfinite:
                targets.use(fbo)
                self.draw(scene, technique, view, clamp=clamp, flip_y=True, cull=cull, nonfinite=nonfinite)
            if mask or nonfinite:  # one read of all four channels: alpha is the coverage (and the flag)
                rgba = targets.read(fbo, w, rows, 4)
                frame = Frame(np.ascontiguousarray(rgba[..., :3]), mask=rgba[..., 3] > (127 if uint8 else 0.5))
                if nonfinite:
                    frame.nonfinite = rgba[..., 3] > 1.5
            if samples > 1:
                # The mask and the flag above came from the single-sample pass: a resolved alpha is
                # a coverage fraction (and a flag averaged away), not the pixel centre's coverage.
                self._resolved(scene, technique, view, fbo, samples, w, rows, clamp=clamp, cull=cull,
                               nonfinite=nonfinite)
                color = targets.read(fbo, w, rows, 3)
                frame = Frame(color) if not (mask or nonfinite) else dataclasses.replace(frame, color=color)
            elif not (mask or nonfinite):
                frame = Frame(targets.read(fbo, w, rows, 3))
            if clamp and not uint8 and self.draw_list.glass:  # glass over a float target: the sum's clamp
                frame.color = np.clip(frame.color, 0.0, 1.0)
            if depth or normal:
                buf = self.passes.buffers(scene, technique, view, w, rows)
                covered = buf[..., 3] > 0.0
                if depth:
                    frame.depth = np.where(covered, buf[..., 3], 0.0).astype("f4")
                if normal:
                    frame.normal = np.where(covered[..., None], buf[..., :3], 0.0).astype("f4")
            if face:
                frame.face = self.passes.face_ids(scene, technique, view, w, rows)
            if shadow:
                frame.shadow = self.passes.shadow_masks(scene, view, w, rows, cull)
        finally:
            targets.band_viewport = None
        return frame

    def _resolved(self, scene: Scene, technique, view: View, fbo: moderngl.Framebuffer, samples: int,
                  w: int, h: int, *, clamp: bool, cull: bool, nonfinite: bool = False) -> None:
        """The picture drawn into a multisample target and resolved (each pixel the mean of its samples)
        into ``fbo``. Fragments are still shaded once, at the pixel centre (no centroid, no sample shading),
        so a pixel one facet covers gets exactly the single-sample value."""
        ms = self.targets.multisample(fbo, samples, w, h)
        self.targets.use(ms)
        self.draw(scene, technique, view, clamp=clamp, flip_y=True, cull=cull, nonfinite=nonfinite)
        self.ctx.copy_framebuffer(fbo, ms)

    def draw(self, scene: Scene, technique, view: View, *, clamp: bool, flip_y: bool,
             cull: bool, panel: tuple[int, int, int, int] | None = None, nonfinite: bool = False) -> None:
        """The picture into the bound target: the shadow maps if the lights cast any, the background, the objects."""
        if shadows.any_shadows(scene):  # the frame's size sizes the maps' tiles
            self.shadow_maps.draw(scene, view, self.frame_size(scene))
        self.state.frame(flip_y, cull)
        bg = np.asarray(scene.render.background, dtype=np.float64)
        if clamp:  # the background obeys the same single clamp as the shaded pixels
            bg = np.clip(bg, 0.0, 1.0)
            if scene.srgb:
                bg = srgb.encode(bg)
        self.ctx.clear(*bg, 0.0, depth=1.0, viewport=panel)  # a panel clears only itself
        self.draw_list.draw(scene, technique, view, clamp, flip_y, nonfinite)


def stitched(parts, w: int, h: int) -> Frame:
    """The whole w × h frame from its bands, ``(first row, band's Frame)`` top first: each band's rows of
    every array it holds into the whole frame's arrays of that kind."""
    frame, masks = None, None
    for y0, part in parts:
        rows = part.color.shape[0]
        if part.shadow is not None:  # a dict of arrays, one per shadowed light: each band's rows into the whole frame's
            masks = masks or {i: np.empty((h, w), np.int8) for i in part.shadow}
            for i, band in part.shadow.items():
                masks[i][y0:y0 + rows] = band
            part.shadow = None
        if frame is None:  # the whole frame's arrays, of each band's kinds
            frame = Frame(**{f.name: None if getattr(part, f.name) is None else
                             np.empty((h, *getattr(part, f.name).shape[1:]), getattr(part, f.name).dtype)
                             for f in dataclasses.fields(part)})
        for f in dataclasses.fields(part):
            if getattr(part, f.name) is not None:
                getattr(frame, f.name)[y0:y0 + rows] = getattr(part, f.name)
    frame.shadow = masks
    return frame
