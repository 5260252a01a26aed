"""
Phong, Blinn–Phong and glTF's BRDF
==================================

The illumination model is the formula; the shading model is where it is evaluated. Here the shading is
Phong's (the formula per pixel) and the formula changes: the course's Phong model (R·V), Blinn–Phong (N·H,
the same ka, kd, ks and exponent: its highlight is wider at one exponent), and glTF 2.0's metallic-roughness
BRDF, once as a rough grey plastic of base colour kd (its diffuse is the classic Lambert term, the π in its light term sees to
that; it is brighter in the shade, where glTF's BRDF, which has no ka, meets the ambient light with its whole
albedo) and once as a polished gold metal (no diffuse at all: the colour is in the reflection). The command line
gives each with ``--illumination``, e.g.
``shadeview render meshes/uvsphere-32x16.obj --illumination pbr --set material.metallic=1 -o gold.png``.
"""

import dataclasses
import os
from pathlib import Path

import shadeview

from shadeview import Renderer, Scene
from shadeview.lesson.compare import labelled_strip

ROOT = Path(shadeview.__file__).resolve().parents[1]  # the checkout: meshes/ beside shadeview/
out = Path(os.environ.get("SHADEVIEW_EXAMPLES_OUT", "."))

sphere = Scene.from_mesh(ROOT / "meshes" / "uvsphere-32x16.obj").with_overrides(width=200, height=200)
m = sphere.material
materials = {
    "phong": dataclasses.replace(m, illumination="phong"),
    "blinn": dataclasses.replace(m, illumination="blinn"),
    # the base colour the classic kd, so the diffuse parts of the first three can be compared
    "pbr, plastic": dataclasses.replace(m, illumination="pbr", base_color=m.kd, metallic=0.0, roughness=0.6),
    "pbr, gold": dataclasses.replace(m, illumination="pbr", base_color=(1.0, 0.77, 0.34), metallic=1.0,
                                     roughness=0.3),
}
with Renderer() as renderer:
    panels = [renderer.render_image(sphere.replace(material=mat), "phong") for mat in materials.values()]
strip = labelled_strip(panels, list(materials))
picture = out / "illumination.png"
strip.save(picture)
