"""Flat | Gouraud | Phong side by side in one labelled picture."""

from __future__ import annotations

from .shading_models import LABELS, NAMES


def compare_strip(renderer, scene, gap: int = 4):
    """A PIL image of the three shading models of ``scene``, labelled, left to right."""
    from PIL import Image, ImageDraw

    panels = [renderer.render_image(scene, shading=s) for s in NAMES]
    h, w = panels[0].shape[:2]
    strip = Image.new("RGB", (3 * w + 2 * gap, h), (255, 255, 255))
    draw = ImageDraw.Draw(strip)
    for i, (name, panel) in enumerate(zip(NAMES, panels)):
        x = i * (w + gap)
        strip.paste(Image.fromarray(panel), (x, 0))
        draw.text((x + 6, 6), LABELS[name], fill=(255, 255, 255))
    return strip
