"""One tab's picture: the ViewerState composed off-screen by the core Renderer, then encoded.

The plain view and each compare panel are ``Renderer.render_frame`` quantised
by ``to_uint8``, exactly what ``shadeview render`` writes, so a frame at rest
is bit-identical to it. Wireframe and normal overlays exist only in
``Renderer.draw`` (the desktop viewer's path), so those frames are drawn that
way into an 8-bit off-screen framebuffer, as into the desktop viewer's window.
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import moderngl
import numpy as np

from ..compare import LABELS
from ..scene import SHADINGS, Scene
from ..viewer.app import NORMAL_LENGTH, panels
from ..viewer.overlay import text_image
from ..viewer.state import ViewerState
from ..writers import to_uint8

JPEG_QUALITY = 80
PNG_LEVEL = 1  # lossless at any level; level 1 encodes a 960x540 frame in half the time of the default 6


@dataclass(frozen=True)
class Snapshot:
    """Everything a frame needs, copied from a ViewerState on the event loop's thread so the
    render thread never reads a state the next message is changing."""

    width: int
    height: int
    panels: tuple[tuple[int, int, Scene, str], ...]  # (x, width, scene, shading), left to right
    compare: bool
    cull: bool
    wireframe: bool
    normals: bool


def snapshot(state: ViewerState, width: int, height: int) -> Snapshot:
    shadings = SHADINGS if state.compare else (state.shading,)
    tiles = tuple((x, pw, state.scene(pw, height), s) for (x, pw), s in zip(panels(width, len(shadings)), shadings)
                  if pw >= 1)
    return Snapshot(width, height, tiles, state.compare, state.cull, state.wireframe, state.normals)


class Composer:
    """Turns snapshots into uint8 (H, W, 3) pictures, row 0 at the top. Lives on the render thread."""

    def __init__(self, renderer):
        self.renderer = renderer
        self._fbo: moderngl.Framebuffer | None = None

    def compose(self, snap: Snapshot) -> np.ndarray:
        if snap.wireframe or snap.normals:
            image = self._drawn(snap)
        elif len(snap.panels) == 1:  # the common case: the quantised frame is the picture, no copy
            _, _, scene, shading = snap.panels[0]
            image = to_uint8(self.renderer.render_frame(scene, shading, cull=snap.cull).color)
        else:
            image = np.zeros((snap.height, snap.width, 3), np.uint8)
            for x, pw, scene, shading in snap.panels:
                frame = self.renderer.render_frame(scene, shading, cull=snap.cull)
                image[:, x:x + pw] = to_uint8(frame.color)
        if snap.compare:
            for x, _, _, shading in snap.panels:
                blend_text(image, [LABELS[shading]], x + 8, 8)
        return image

    def _drawn(self, snap: Snapshot) -> np.ndarray:
        w, h = snap.width, snap.height
        with self.renderer.current() as ctx:
            fbo = self._target(ctx, w, h)
            for x, pw, scene, shading in snap.panels:
                length = NORMAL_LENGTH * scene.mesh.radius if snap.normals else 0.0
                self.renderer.draw(scene, shading, fbo, (x, 0, pw, h), cull=snap.cull, wireframe=snap.wireframe,
                                   normals=length)
            data = fbo.read(viewport=(0, 0, w, h), components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1].copy()

    def _target(self, ctx: moderngl.Context, w: int, h: int) -> moderngl.Framebuffer:
        if self._fbo is not None and self._fbo.size == (w, h):
            return self._fbo
        fbo = ctx.framebuffer([ctx.renderbuffer((w, h), 4)], ctx.depth_renderbuffer((w, h)))
        fbo.use()  # moderngl re-binds the previous framebuffer after making one; never leave a deleted one bound
        self.release()
        self._fbo = fbo
        return fbo

    def release(self) -> None:
        if self._fbo is not None:
            with self.renderer.current():
                for att in (*self._fbo.color_attachments, self._fbo.depth_attachment):
                    att.release()
                self._fbo.release()
            self._fbo = None


def blend_text(image: np.ndarray, lines: list[str], x: int, y: int) -> None:
    """Draw the viewer's text box (the same Pillow image as the desktop overlay) onto ``image`` in place."""
    text = text_image(lines)
    h = min(text.shape[0], image.shape[0] - y)
    w = min(text.shape[1], image.shape[1] - x)
    if h <= 0 or w <= 0:
        return
    src = text[:h, :w].astype(np.float32)
    alpha = src[..., 3:] / 255.0
    dst = image[y:y + h, x:x + w].astype(np.float32)
    image[y:y + h, x:x + w] = (src[..., :3] * alpha + dst * (1.0 - alpha) + 0.5).astype(np.uint8)


def encode(image: np.ndarray, fmt: str) -> bytes:
    """PNG (lossless: the exact frame) or JPEG (the frames of a moving view)."""
    from PIL import Image

    buf = io.BytesIO()
    if fmt == "png":
        Image.fromarray(image).save(buf, format="PNG", compress_level=PNG_LEVEL)
    else:
        Image.fromarray(image).save(buf, format="JPEG", quality=JPEG_QUALITY)
    return buf.getvalue()
