"""``shadeview render``: a picture, a comparison strip, the terms, a profile, a slide with its caption, or a
turntable, written atomically."""

from __future__ import annotations

import math
import os

import numpy as np

from shadeview.cli.inputs import file_camera, load_input
from shadeview.cli.notes import note_idle_flags, note_lights, note_no_cast_shadow, note_samples
from shadeview.core.errors import ShadeviewError


def cmd_render(args) -> int:
    from shadeview.gpu.renderer import Renderer
    from shadeview.io.writers import check_output_path, write_bands, write_image, write_pil

    _check_modes(args)
    if args.turntable is not None:
        return cmd_turntable(args)
    suffix = check_output_path(args.output)
    if (args.compare or args.profile is not None) and suffix != ".png":
        raise ShadeviewError(f"{args.output}: --{'compare' if args.compare else 'profile'} writes a PNG picture")
    slide = _slide_name(args)
    if slide is not None and args.compare is None:
        from shadeview.lesson.slides import compare

        args.compare = compare(slide) and suffix == ".png" and not (args.terms or args.profile is not None)
    scene = load_input(args)
    if args.camera is not None:
        scene = scene.replace(camera=file_camera(args))
    w, h = args.size or (None, None)
    scene = scene.with_overrides(shading=args.shading, width=w, height=h, samples=args.samples)
    caption = _caption_text(args, slide, scene)
    if caption is not None and suffix != ".png":
        raise ShadeviewError(f"{args.output}: a caption is drawn on a PNG picture")
    if args.profile is not None and not 0 <= args.profile < scene.render.height:
        raise ShadeviewError(f"--profile: row {args.profile} is outside the picture's rows 0 to "
                             f"{scene.render.height - 1}")
    note_idle_flags(args, scene)
    note_lights(scene)
    with Renderer(backend=args.backend) as renderer:
        note_samples(renderer, scene)
        note_no_cast_shadow(args, renderer, scene)
        if slide is not None and suffix == ".png" and not (args.terms or args.profile is not None):
            write_pil(args.output, _slide_picture(renderer, slide, scene, args.compare, caption, args.lang))
        elif args.compare:
            from shadeview.lesson.compare import compare_strip

            write_pil(args.output, _with_caption(compare_strip(renderer, scene), caption))
        elif caption is not None and not args.terms and args.profile is None:
            from PIL import Image

            write_pil(args.output, _with_caption(Image.fromarray(renderer.render_image(scene)), caption))
        elif args.terms:
            from shadeview.lesson.terms import stacked_terms, terms_strip

            if suffix == ".png":
                write_pil(args.output, _with_caption(terms_strip(renderer, scene), caption))
            else:
                write_image(args.output, stacked_terms(renderer, scene))
        elif args.profile is not None:
            from shadeview.lesson.profile import profile_picture

            picture = profile_picture(renderer, scene, args.profile)
            if caption is None:
                write_image(args.output, picture)
            else:
                from PIL import Image

                write_pil(args.output, _with_caption(Image.fromarray(picture), caption))
        else:
            # A PNG holds 8 bits a channel: the 8-bit target gives those bytes for less work than floats. The
            # frame is streamed to the file band by band, so the host holds one band of it, whatever its size.
            w, h = scene.render.width, scene.render.height
            write_bands(args.output, w, h, renderer.render_bands(scene, uint8=suffix == ".png"))
    print(os.path.abspath(args.output))
    return 0


def _check_modes(args) -> None:
    """--compare, --turntable, --terms and --profile each make their own picture: one at a time."""
    given = [name for name, on in (("--compare", args.compare), ("--turntable", args.turntable is not None),
                                   ("--terms", args.terms), ("--profile", args.profile is not None)) if on]
    if len(given) > 1:
        raise ShadeviewError(f"{' and '.join(given)} cannot be combined")


def _slide_name(args):
    from shadeview.lesson.slides import name_of, slide

    name = name_of(args.input)
    if name is not None:
        slide(name)  # an unknown one is one line before anything else
    return name


def _caption_text(args, slide, scene):
    """The sentence under the picture: the slide's with --caption, else the scene file's caption key, else None."""
    from shadeview.lesson import slides

    if getattr(args, "caption", False):
        if slide is not None:
            return slides.caption(slide, args.lang)
        if not scene.caption:
            raise ShadeviewError("--caption: the scene has no caption key, and it is not a slide:NAME")
    if scene.caption:
        return scene.caption.get(args.lang) or next(iter(scene.caption.values()))
    return None


def _with_caption(image, caption):
    from shadeview.lesson.compare import captioned

    return image if caption is None else captioned(image, caption)


def _slide_picture(renderer, slide, scene, compare, caption, lang):
    from shadeview.lesson.compare import captioned
    from shadeview.lesson.slides.picture import picture

    image = picture(renderer, slide, scene, compare)
    return image if caption is None else captioned(image, caption, title=f"slide:{slide}")


TURNTABLE_SUFFIXES = {".gif": "GIF", ".webp": "WEBP", ".png": "PNG"}


FRAME_MS = 40  # 25 frames a second; GIF stores hundredths, and browsers slow anything under 20 ms


def cmd_turntable(args) -> int:

    from PIL import Image

    from shadeview.core.progress import Progress
    from shadeview.gpu.renderer import Renderer
    from shadeview.io.writers import atomic_write, check_output_path

    suffix = check_output_path(args.output, tuple(TURNTABLE_SUFFIXES), "--turntable writes .gif, .webp or .png (APNG), not")
    if not 2 <= args.turntable <= 3600:
        raise ShadeviewError(f"--turntable must be between 2 and 3600 frames, got {args.turntable}")
    if args.compare:
        raise ShadeviewError("--turntable and --compare cannot be combined")
    scene = load_input(args)
    w, h = args.size or (None, None)
    scene = scene.with_overrides(shading=args.shading, width=w, height=h, samples=args.samples)
    frames = []
    progress = Progress("turntable", args.turntable, unit="frames", bar=True)
    with Renderer(backend=args.backend) as renderer:
        for i in range(args.turntable):
            spun = turntable_scene(scene, 2.0 * math.pi * i / args.turntable)
            frames.append(Image.fromarray(renderer.render_image(spun)))
            progress.update()
    progress.close()
    fmt = TURNTABLE_SUFFIXES[suffix]
    extra = {"lossless": True} if fmt == "WEBP" else {}
    atomic_write(args.output, lambda fh: frames[0].save(fh, format=fmt, save_all=True, append_images=frames[1:],
                                                         duration=FRAME_MS, loop=0, **extra))
    print(os.path.abspath(args.output))
    return 0


def turntable_scene(scene, angle: float):
    """The scene seen after the object turned by ``angle`` about the camera's up axis.

    The camera and the lights go round it together, so the object turns under
    lights that stay where they were relative to the viewer, as on a turntable.
    """
    import dataclasses

    from shadeview.model.camera import rotation_about

    cam = scene.camera
    target = np.asarray(cam.target, dtype=np.float64)
    rot = rotation_about(cam.up, angle)
    turn = lambda p: tuple(target + rot @ (np.asarray(p, dtype=np.float64) - target))

    def light(l):
        changes = {}
        if hasattr(l, "position"):
            changes["position"] = turn(l.position)
        if hasattr(l, "direction"):
            changes["direction"] = tuple(rot @ np.asarray(l.direction, dtype=np.float64))
        return dataclasses.replace(l, **changes)

    return scene.replace(camera=dataclasses.replace(cam, eye=turn(cam.eye)), lights=tuple(light(l) for l in scene.lights))
