"""The command line's argument types and the options several commands share: one place that words them, so
``render``, ``view``, ``serve`` and ``explain`` say the same thing of the same flag."""

from __future__ import annotations

import argparse
import re
import sys


EXIT_USAGE = 2


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, not argparse's usage block
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(EXIT_USAGE)


def size_type(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 512x512, got {text!r}") from None
    # The one rule of a size (shadeview.model.settings), which the notebook and the page's server apply too;
    # imported here, not at the top, so that a command without --size never loads numpy for it.
    from shadeview.core.errors import ShadeviewError
    from shadeview.model.settings import check_size

    try:
        return check_size((w, h))
    except ShadeviewError:
        raise argparse.ArgumentTypeError(f"width and height must be positive, got {text!r}") from None


def define_type(text: str) -> tuple[str, str]:
    key, sep, value = text.partition("=")
    if not sep or not re.fullmatch(r"[A-Za-z_]\w*", key) or not re.fullmatch(r"[-+]?[\w.]+", value):
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE such as NUM_DIR_LIGHTS=2, got {text!r}")
    return key, value


def pixel_type(text: str) -> tuple[int, int]:
    try:
        x, y = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in pixels, got {text!r}") from None
    if x < 0 or y < 0:
        raise argparse.ArgumentTypeError(f"a pixel's coordinates are 0 or more, got {text}")
    return x, y


def crease_type(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected degrees, got {text!r}") from None
    if not 0.0 <= value <= 180.0:
        raise argparse.ArgumentTypeError(f"must lie in [0, 180] degrees, got {text}")
    return value


def add_illumination_option(parser) -> None:
    from shadeview.model.materials import ILLUMINATIONS

    parser.add_argument("--illumination", choices=ILLUMINATIONS,
                        help="every material's illumination model: phong (R·V, the default but for glTF), blinn "
                             "(Blinn–Phong, N·H), pbr (glTF 2.0's metallic-roughness BRDF; a glTF file's default)")


def add_samples_option(parser) -> None:
    parser.add_argument("--samples", type=int, choices=(1, 2, 4, 8), metavar="N",
                        help="MSAA samples of the picture: 1, 2, 4 or 8 (default: the scene's render.samples, "
                             "else 1 on a software GL, 4 on a GPU)")


def exposure_type(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number such as 0.5, got {text!r}") from None
    if not (value > 0.0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def add_exposure_options(parser) -> None:
    """--exposure and --tone-map: render.exposure and render.tone_map, applied before the clamp."""
    parser.add_argument("--exposure", type=exposure_type, metavar="X", help="scale the lit picture by X before the "
                        "clamp (default: the scene's render.exposure, 1): a glTF file's lights are in lux and candela")
    parser.add_argument("--tone-map", choices=("none", "khronos_neutral"), help="then map it into [0, 1]: "
                        "khronos_neutral is Khronos PBR Neutral, the glTF sample viewer's (default: the scene's "
                        "render.tone_map, none)")


def add_normals_options(parser) -> None:
    """--normals and --crease, which every command that opens a bare mesh file takes."""
    from shadeview.model.mesh import NORMAL_MODES

    parser.add_argument("--normals", choices=[m for m in NORMAL_MODES if m != "exact"],
                        help="vertex normals for a bare mesh file (default auto: the file's own, else angle "
                        "with creases)")
    parser.add_argument("--crease", type=crease_type, metavar="DEG",
                        help="split vertices where faces bend by more than DEG degrees (default 60 up to "
                        "500,000 faces)")


def add_set_option(parser) -> None:
    """--set KEY=VALUE, repeatable: render, explain, view and serve take the same keys (shadeview/io/overrides.py)."""
    parser.add_argument("--set", action="append", metavar="KEY=VALUE", default=[],
                        help="change one value of the scene, in its file's keys: material.shininess=8, "
                        "lights[1].position=[1,2,3], lights[0].attenuation=[1,0.1,0.01], lights[2].cutoff=25, "
                        "ambient=0, camera.fov=30, objects[0].material.kd=0.5; repeat for several")


def add_slide_options(parser) -> None:
    parser.add_argument("--caption", action="store_true", help="draw the slide's sentence of the chapter under the "
                        "picture (a scene file's caption key is drawn without it)")
    parser.add_argument("--lang", choices=("en", "fr"), default="en", help="the caption's language: en (default) "
                        "or fr, the chapter's own French")
    parser.add_argument("--no-compare", dest="compare", action="store_false", help="a slide that reads best as "
                        "flat | Gouraud | Phong drawn alone, in its own shading")
    parser.set_defaults(compare=None)


def add_deck_parser(sub) -> None:
    d = sub.add_parser("slides", help="write the course's whole deck: every slide as a captioned PNG, and one "
                       "HTML page or PDF of them all")
    d.add_argument("-o", "--output", required=True, metavar="DIR", help="the folder (made if missing)")
    d.add_argument("--lang", choices=("en", "fr"), default="en", help="the captions' language (default en)")
    d.add_argument("--format", choices=("html", "pdf", "both"), default="both", help="the page of all slides: a "
                   "self-contained deck.html (PNGs as data URIs), deck.pdf (one slide a page), or both (default)")
    d.add_argument("--backend", default="auto", help="GL backend (default auto: EGL, then OSMesa)")
