"""The notes a command prints on stderr when a flag changes nothing or is drawn with less than it asked:
one line each, never an error."""

from __future__ import annotations

import dataclasses
import sys

import numpy as np


def note(text: str) -> None:
    print(f"shadeview: note: {text}", file=sys.stderr)


def note_samples(renderer, scene) -> None:
    """A request past this GL's samples is drawn with what it has: say so, once, on stderr."""
    want, got = scene.render.samples, renderer.samples_for(scene)
    if want is not None and got < want:
        print(f"shadeview: note: {want} samples asked, this GL draws at most {got}", file=sys.stderr)


def note_lights(scene) -> None:
    """Where a mesh file holds lights of its own (glTF's KHR_lights_punctual), which lights the picture has."""
    if scene.lights_note:
        note(f"lights: {scene.lights_note}")


def note_idle_flags(args, scene) -> None:
    """A flag of ``render`` that changes nothing in this picture says why, one line each on stderr."""
    if args.shading and (args.compare or args.profile is not None):
        note(f"--shading {args.shading} changes nothing: --{'compare' if args.compare else 'profile'} "
              "draws every shading model")
    if getattr(args, "shadows", False) and not any(light.type != "ambient" for light in scene.lights):
        note("--shadows changes nothing: the scene has only ambient light, and only a directional, point or spot "
              "light casts a shadow")
    flat = scene.render.shading == "flat" and not (args.compare or args.profile is not None)
    given = [f for f, on in (("--normals", args.normals), ("--crease", getattr(args, "crease", None) is not None)) if on]
    if flat and given:
        note(f"{' and '.join(given)} change{'s' if len(given) == 1 else ''} nothing: flat shading lights each "
              "facet with its own geometric normal, not the vertex normals")


def note_no_cast_shadow(args, renderer, scene) -> None:
    """--shadows that darken no pixel of the picture say so: under the default light, which sits beside the eye,
    every shadow hides behind the surface that casts it (README, "Shadows")."""
    from shadeview.model.scene import default_lights
    from shadeview.gpu.shadows import SHADOW_CAST

    if not getattr(args, "shadows", False) or args.turntable is not None or all(
            light.type == "ambient" for light in scene.lights):
        return
    frame = renderer.render_frame(scene, shadow=True)
    cast = sum(int(np.count_nonzero(plane == SHADOW_CAST)) for plane in (frame.shadow or {}).values())
    if cast:
        return
    pixels = f"0 of {scene.render.width * scene.render.height:,} pixels change"
    unshadowed = tuple(dataclasses.replace(light, shadows=False) if light.type != "ambient" else light
                       for light in scene.lights)
    if unshadowed == default_lights(scene.bounds, scene.camera):
        note(f"--shadows changes nothing ({pixels}): the default light sits beside the eye, so every shadow "
              "hides behind its caster; a scene file's lights away from the camera show them")
    else:
        note(f"--shadows changes nothing ({pixels}): no visible point lies in another surface's shadow")
