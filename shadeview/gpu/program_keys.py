"""Which program each pass draws an object with, in one place: the picture's (its technique's key), the
shadow-mask and inspector passes' (the picture's key with one bit more), the buffers', facet numbers',
shadow maps' and overlays' (an unlit stage of variants.UNLIT_PROGRAMS). No GL.
"""

from __future__ import annotations

import dataclasses

from shadeview.gpu.variants import key_for, widened
from shadeview.model.scene import Object, Scene


def picture(technique, scene: Scene, obj: Object, *, clamp: bool, flip_y: bool, nonfinite: bool = False,
            live: bool = False):
    """``live``: the key widened to every feature a uniform's value can turn on (``variants.widened``)."""
    key = technique.key(scene, obj, clamp=clamp, flip_y=flip_y, nonfinite=nonfinite)
    return widened(key) if live else key


def shadow_mask(key):
    """The mask pass writes a light's code where the picture writes a colour, every object opaque."""
    return dataclasses.replace(key, shadow_mask=True, alpha_blend=False,
                               **({"transmission": False} if getattr(key, "transmission", False) else {}))


def probe(technique, scene: Scene, obj: Object, live: bool = False):
    """The inspector's pass: the pictures' values unclamped, drawn as the offscreen frame is (flipped)."""
    return dataclasses.replace(picture(technique, scene, obj, clamp=False, flip_y=True, live=live), probe=True)


def buffers(scene: Scene, stage: str, obj: Object, *, face_normals: bool):
    """The buffers' or facet numbers' pass: one program for every opaque object; a masked one's has its
    cut-out (alpha_frag.glsl)."""
    return key_for(scene, stage, face_normals=face_normals, obj=obj)


def shadow_map(scene: Scene, obj: Object):
    return key_for(scene, "shadow", flip_y=False, obj=obj)


def overlay(scene: Scene):
    return key_for(scene, "unlit", flip_y=False)
