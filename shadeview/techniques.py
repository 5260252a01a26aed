"""Techniques: the one seam through which the renderer draws lit objects. No GL.

A technique is a variant key builder (which program an object needs), the
vertex attributes that program may read with their layout (``gpu_mesh``'s
"smooth" indexed buffers, or "flat", where every facet owns its provoking
vertex), and a uniform builder (the values of every uniform the program has).
The renderer draws any registered technique by name, with the same grouping,
culling, targets and read-back as the three shading models, which are simply
the first three registered. A technique of one's own (the benchmark's "no
skip" twins, an experiment) registers here and is drawn by
``Renderer.render_frame(scene, name)``.

A key is any hashable object with ``files`` (vertex and fragment shader
names), ``defines()`` and ``lit``; an ``edit(which, text)`` method, where a key
has one, rewrites the assembled GLSL (``which`` is "vert" or "frag") before it
is compiled, so a twin can change one line without a copy of the file.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .variants import key_for, light_uniforms

SMOOTH_ATTRIBUTES = ("a_pos", "a_normal", "a_color", "a_uv")
FLAT_ATTRIBUTES = ("a_pos", "a_centroid", "a_face_normal", "a_color", "a_uv")


@dataclass(frozen=True)
class Technique:
    name: str
    # (scene, obj, clamp=, flip_y=, nonfinite=) -> the key of the program that draws obj
    key: Callable[..., object]
    attributes: tuple[str, ...]  # bound where the program reads them, and uploaded only then
    layout: str  # "smooth" or "flat"
    # (key, scene, origin, eye, material) -> {uniform: value}, positions relative to origin; u_mvp and
    # u_offset are the renderer's
    uniforms: Callable[..., dict[str, np.ndarray]]
    strict: bool = True  # False: values the compiled program does not have are dropped, not an error


def _model_key(stage: str):
    def key(scene, obj, *, clamp: bool = True, flip_y: bool = True, nonfinite: bool = False):
        return key_for(scene, stage, clamp=clamp, flip_y=flip_y, nonfinite_flag=nonfinite, obj=obj)
    return key


_REGISTRY: dict[str, Technique] = {}


def register(technique: Technique) -> Technique:
    """Add (or replace) a technique under its name; returns it."""
    if technique.layout not in ("smooth", "flat"):
        raise ValueError(f"technique {technique.name}: layout must be smooth or flat, not {technique.layout!r}")
    _REGISTRY[technique.name] = technique
    return technique


def get(name: str) -> Technique | None:
    return _REGISTRY.get(name)


def names() -> tuple[str, ...]:
    return tuple(_REGISTRY)


register(Technique("flat", _model_key("flat"), FLAT_ATTRIBUTES, "flat", light_uniforms))
register(Technique("gouraud", _model_key("gouraud"), SMOOTH_ATTRIBUTES, "smooth", light_uniforms))
register(Technique("phong", _model_key("phong"), SMOOTH_ATTRIBUTES, "smooth", light_uniforms))
