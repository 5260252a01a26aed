"""The three shading models, in one table: everything else that names them derives from it. No GL.

The models differ only in *where* the one illumination function
(``shaders/illumination_pars.glsl``) is evaluated: once per facet, per vertex, or per
pixel. A row says which entry programs do that, which vertex layout feeds them
(``gpu_mesh``: "flat", where every facet owns its provoking vertex, or the
"smooth" indexed buffers) and which attributes they may read. The variant key
of a model is ``variants.key_for`` at the model's name; ``techniques`` turns
each row into the technique the renderer draws. The scene's ``shading`` choice,
the comparison strip's and the viewer's labels, the viewer's keys and help
lines (``viewer.bindings``) and the benchmark's chart all read this table, so a
fourth model is one more row here (and its two shader files).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ShadingModel:
    name: str  # the scene file's `shading`, the command line's --shading, the technique's name
    label: str  # the pictures' and the viewer's caption
    evaluated: str  # where the illumination is evaluated, in the README's words
    vertex: str  # the entry programs in shaders/
    fragment: str
    layout: str  # gpu_mesh's vertex layout: "flat" or "smooth"
    attributes: tuple[str, ...]  # what the programs may read; uploaded and bound only where they do
    chart_color: str  # the benchmark chart's matplotlib colour
    # Whether the model can show a normal map: only one evaluated per pixel sees detail smaller than a facet.
    normal_map: bool = False
    # The viewer's keys for the model (the window's key names), and their help line; empty: "<label> shading".
    # A new row takes keys no other binding has (4-9 are the view presets): viewer.bindings refuses a clash.
    keys: tuple[str, ...] = ()
    key_help: str = ""

    @property
    def help(self) -> str:
        return self.key_help or f"{self.label} shading"

    @property
    def files(self) -> tuple[str, str]:
        return (self.vertex, self.fragment)


SMOOTH_ATTRIBUTES = ("a_pos", "a_normal", "a_color", "a_uv", "a_uv2")
FLAT_ATTRIBUTES = ("a_pos", "a_centroid", "a_face_normal", "a_color", "a_uv", "a_uv2", "a_centroid_uv", "a_centroid_uv2")

MODELS = (
    # flat shading has highlights too (the whole formula, once per facet): "flat", not "Lambert"
    ShadingModel("flat", "flat", "once per facet, at its centroid with its geometric normal",
                 "flat.vert", "flat.frag", "flat", FLAT_ATTRIBUTES, "tab:blue",
                 keys=("F", "1"), key_help="flat shading: one colour per facet, lit at its centre"),
    ShadingModel("gouraud", "Gouraud", "at each vertex, the intensities interpolated",
                 "gouraud.vert", "gouraud.frag", "smooth", SMOOTH_ATTRIBUTES, "tab:orange",
                 keys=("G", "2")),
    ShadingModel("phong", "Phong", "at each pixel, with the interpolated normal renormalised",
                 "phong.vert", "phong.frag", "smooth", SMOOTH_ATTRIBUTES + ("a_tangent",), "tab:green",
                 normal_map=True, keys=("P", "3")),
)

NAMES = tuple(m.name for m in MODELS)
LABELS = {m.name: m.label for m in MODELS}
_BY_NAME = {m.name: m for m in MODELS}


def model(name: str) -> ShadingModel | None:
    """The row of the model called ``name``, or None for a name that is not a shading model."""
    return _BY_NAME.get(name)
