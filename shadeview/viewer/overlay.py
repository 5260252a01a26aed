"""Text on top of the viewer's frame, drawn with Pillow into a texture."""

from __future__ import annotations

import moderngl
import numpy as np

from ..variants import VariantKey

PADDING = 6


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has one bitmap size
        return ImageFont.load_default()


def text_image(lines: list[str], *, size: int = 14, color=(255, 255, 255), box=(0, 0, 0, 170)) -> np.ndarray:
    """RGBA uint8 (H, W, 4) of ``lines`` on a translucent box, row 0 at the top."""
    from PIL import Image, ImageDraw

    font = _font(size)
    probe = ImageDraw.Draw(Image.new("RGBA", (1, 1)))
    boxes = [probe.textbbox((0, 0), line or " ", font=font) for line in lines]
    line_h = max(b[3] for b in boxes) + 3
    width = max(b[2] for b in boxes) + 2 * PADDING
    image = Image.new("RGBA", (width, line_h * len(lines) + 2 * PADDING), box)
    draw = ImageDraw.Draw(image)
    for i, line in enumerate(lines):
        draw.text((PADDING, PADDING + i * line_h), line, font=font, fill=color)
    return np.asarray(image)


class Overlay:
    """Draws text images at pixel positions of the current framebuffer."""

    def __init__(self, renderer):
        self.renderer = renderer
        self.ctx: moderngl.Context = renderer.ctx
        self._cache: dict[tuple, moderngl.Texture] = {}
        self._vaos: dict[int, moderngl.VertexArray] = {}

    def draw_text(self, lines: list[str], x: int, y_top: int, screen: tuple[int, int], **style) -> None:
        """Draw ``lines`` with their top-left corner at pixel (x, y_top) from the top-left of the screen."""
        key = (tuple(lines), tuple(sorted(style.items())))
        tex = self._cache.get(key)
        if tex is None:
            img = text_image(lines, **style)
            tex = self.ctx.texture((img.shape[1], img.shape[0]), 4, np.ascontiguousarray(img[::-1]).tobytes())
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
            if len(self._cache) > 32:
                for old in self._cache.values():
                    old.release()
                self._cache.clear()
            self._cache[key] = tex
        w, h = screen
        tw, th = tex.size
        x0, x1 = 2 * x / w - 1, 2 * (x + tw) / w - 1
        y1, y0 = 1 - 2 * y_top / h, 1 - 2 * (y_top + th) / h
        prog = self.renderer.programs.get(VariantKey("hud", flip_y=False))
        prog.set_uniforms({"u_rect": np.array([x0, y0, x1, y1])})
        tex.use(0)
        prog.set_sampler("u_text", 0)
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.enable(moderngl.BLEND)
        self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self.ctx.viewport = (0, 0, w, h)
        vao = self._vaos.get(prog.program.glo)
        if vao is None:
            vao = self._vaos[prog.program.glo] = self.ctx.vertex_array(prog.program, [])
        vao.render(moderngl.TRIANGLE_STRIP, vertices=4)
        self.ctx.disable(moderngl.BLEND)

    def forget_programs(self) -> None:
        """Drop the vertex arrays of programs a shader reload replaced."""
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()

    def release(self) -> None:
        for obj in (*self._cache.values(), *self._vaos.values()):
            obj.release()
        self._cache.clear()
        self._vaos.clear()
