"""The illumination model's terms as pictures: ambient, diffuse, specular and emission, which add up to the render.

    I = E + C·ka·ΣIa + C·Σ f·kd·Ip·max(N·L, 0) + Σ f·ks·Ip·max(R·V, 0)^n
        emission  ambient     diffuse                specular

Each term is the renderer's own picture of a copy of the scene in which every
other term is switched off: the lights it does not use left out, the other
coefficients of every object's material set to 0. So a term is shaded by the
same programs, in the same model, as the full render, and the terms of
``clamp=False`` (linear, unclamped) add up to its ``sum``, within float32
rounding, because the formula is a sum before its one clamp.

An unlit material (I = E + C·kd) belongs to ``emission``: what a surface shows
with no light at all. ``emission`` is there only where some object emits (a
``ke`` above 0) or is unlit. The background is in no term (each term's is 0);
``sum`` is the full render, background and all. A blended material's terms are
each laid over the same term of what is behind it, by the same opacity, which
keeps the sum (with clamp=False the blender mixes unclamped values).

Blinn–Phong (``illumination = "blinn"``) splits as Phong does. glTF's BRDF (``pbr``) has no coefficient that
turns one lobe off: a scene with a ``pbr`` material gives ``direct`` (every direct light's diffuse and specular
together) in place of ``diffuse`` and ``specular``; its ambient and emission terms are apart as before.

Pure Python and numpy: the renderer is passed in; no GL here.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from shadeview.core.srgb import encode
from shadeview.gpu.variants import texture_alpha

TERMS = ("ambient", "diffuse", "specular", "emission")  # the classic models' terms; pbr's "direct" joins two
LABELS = {"ambient": "ambient", "diffuse": "diffuse", "specular": "specular", "direct": "diffuse + specular",
          "emission": "emission", "sum": "sum"}
BLACK = (0.0, 0.0, 0.0)

# What each term keeps: the lights it is lit by, and the material coefficients left as they are (the rest are 0).
_LIGHTS = {"ambient": lambda t: t == "ambient", "diffuse": lambda t: t != "ambient",
           "specular": lambda t: t != "ambient", "direct": lambda t: t != "ambient", "emission": lambda t: False}
_KEEP = {"ambient": ("ka",), "diffuse": ("kd",), "specular": ("ks",), "direct": ("kd", "ks"), "emission": ("ke",)}


def has_pbr(scene) -> bool:
    """Whether some lit object is drawn with glTF's BRDF, whose lobes no coefficient turns off one by one."""
    return any(m.illumination == "pbr" and not m.unlit for m in (scene.material_of(o) for o in scene.objects))


def term_names(scene) -> list[str]:
    """The terms of ``scene`` in order: ambient, diffuse and specular (or ``direct`` under pbr), emission."""
    lobes = ["direct"] if has_pbr(scene) else ["diffuse", "specular"]
    return ["ambient", *lobes] + (["emission"] if has_emission(scene) else [])


def has_emission(scene) -> bool:
    """Whether some object gives light of its own: a ke above 0, or an unlit material (its C·kd)."""
    return any(m.unlit or max(m.ke) > 0 for m in (scene.material_of(o) for o in scene.objects))


def _term_material(material, term):
    if material.unlit:  # E + C·kd: the emission term's alone
        keep = term == "emission"
        return dataclasses.replace(material, kd=material.kd if keep else BLACK, ke=material.ke if keep else BLACK)
    zeroed = {k: BLACK for k in ("ka", "kd", "ks", "ke") if k not in _KEEP[term]}
    if material.illumination == "pbr" and term == "emission":  # no light reaches it: E alone
        zeroed["base_color"] = BLACK
    return dataclasses.replace(material, **zeroed)


def _colour_shows(material, lights) -> bool:
    """Whether the surface colour C multiplies anything: C·kd unlit, C·(ka·ΣIa + Σ kd·...) lit."""
    if material.unlit:
        return max(material.kd) > 0
    types = {light.type for light in lights}
    return (max(material.ka) > 0 and "ambient" in types) or (max(material.kd) > 0 and bool(types - {"ambient"}))


def term_scene(scene, term: str):
    """The copy of ``scene`` whose full render is ``term`` alone (one of ``TERMS``), on a black background."""
    if term not in _KEEP:
        raise ValueError(f"unknown term {term!r}; expected one of {', '.join(_KEEP)}")
    # material_of: the colours as the lighting uses them (an sRGB-coded material decoded where colour is
    # managed), so the copy's materials are linear and need no second decode.
    lights = tuple(light for light in scene.lights if _LIGHTS[term](light.type))
    objects = []
    for o in scene.objects:
        material = _term_material(scene.material_of(o), term)
        changes = {"material": material}
        if o.texture is not None and not _colour_shows(material, lights) and not texture_alpha(material, o):
            # The surface colour multiplies 0 here: the copy goes without the picture, which changes no pixel
            # and saves its upload.
            changes["texture"] = None
        objects.append(dataclasses.replace(o, **changes))
    return scene.replace(objects=tuple(objects), lights=lights,
                         render=dataclasses.replace(scene.render, background=BLACK))


def render_terms(renderer, scene, shading=None, clamp=False) -> dict[str, np.ndarray]:
    """Each term of ``scene`` in the model ``shading`` (the scene's where None), and ``sum``, the full render:
    float32 (H, W, 3) each, in the order of ``term_names`` (ambient, diffuse, specular or, under pbr, direct,
    emission where ``has_emission``), then sum.

    ``clamp=False``: linear and unclamped, so the terms add up to ``sum``. ``clamp=True``: each picture as
    it would be shown on its own: clamped to [0, 1] and, where the scene manages colour, sRGB-encoded
    (``sum`` is then the renderer's clamped picture); these no longer add up."""
    names = term_names(scene)
    out = {}
    for term in names:
        image = renderer.render(term_scene(scene, term), shading, clamp=False)
        if clamp:
            image = np.clip(image, 0.0, 1.0)
            if scene.srgb:
                image = encode(image).astype(np.float32)
        out[term] = image
    out["sum"] = renderer.render(scene, shading, clamp=clamp)
    return out


def terms_strip(renderer, scene, shading=None, gap: int = 4):
    """A PIL image of the terms side by side, labelled, then the sum: each panel clamped (and sRGB-encoded where
    the scene manages colour) for display."""
    from shadeview.lesson.compare import labelled_strip
    from shadeview.io.writers import to_uint8

    pictures = render_terms(renderer, scene, shading, clamp=True)
    return labelled_strip([to_uint8(p) for p in pictures.values()], [LABELS[k] for k in pictures], gap)


def stacked_terms(renderer, scene, shading=None) -> np.ndarray:
    """The linear, unclamped terms and the sum as one float32 (K, H, W, 3) array, in ``render_terms``' order:
    K = 5 where the scene has emission, else 4 (one fewer under pbr: ``direct``)."""
    return np.stack(list(render_terms(renderer, scene, shading, clamp=False).values())).astype(np.float32)
