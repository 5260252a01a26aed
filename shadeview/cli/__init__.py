"""The ``shadeview`` command: ``render``, ``view``, ``serve``, ``bench``, ``batch``, ``explain``, ``slides``,
``shader`` and ``doctor``.

Bad input exits with code 2 and one line on stderr naming the file, key or
argument; no traceback, and no output file is created or replaced. This module
holds the parser and the dispatch; each command lives in the module named for
it (``render``, ``lesson``: explain and slides, ``tools``: the rest), over the
shared ``options``, ``inputs`` and ``notes``.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import warnings

from shadeview.batch import MAX_JOBS
from shadeview.cli.lesson import cmd_explain, cmd_slides
from shadeview.cli.options import add_exposure_options
from shadeview.cli.options import (EXIT_USAGE, Parser, add_deck_parser, add_illumination_option,
                                   add_normals_options, add_samples_option, add_set_option, add_slide_options,
                                   define_type, pixel_type, size_type)
from shadeview.cli.render import cmd_render, turntable_scene
from shadeview.cli.tools import cmd_batch, cmd_bench, cmd_doctor, cmd_serve, cmd_shader, cmd_view
from shadeview.core.errors import ShadeviewError, ShadeviewWarning, Terminated

__all__ = ["build_parser", "main", "turntable_scene"]

COMMANDS = {"render": cmd_render, "view": cmd_view, "serve": cmd_serve, "bench": cmd_bench, "batch": cmd_batch,
            "explain": cmd_explain, "shader": cmd_shader, "slides": cmd_slides, "doctor": cmd_doctor}


def build_parser() -> argparse.ArgumentParser:
    from shadeview.gpu.context import BACKENDS
    from shadeview.model.shading_models import NAMES as SHADINGS

    from shadeview.core.version import __version__

    p = Parser(prog="shadeview", description="Flat, Gouraud and Phong shading of triangle meshes.",
                epilog="Run shadeview COMMAND --help for a command's options and their defaults.")
    p.add_argument("--version", action="version", version=f"shadeview {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    r = sub.add_parser("render", help="render a scene or mesh file to PNG or NPY")
    r.add_argument("input", help="a scene (.toml, .json), a mesh file (.obj .ply .stl .off .glb .gltf) or slide:NAME")
    r.add_argument("-o", "--output", required=True, help="OUT.png (8-bit) or OUT.npy (float32 H×W×3)")
    r.add_argument("--shading", choices=SHADINGS, help="override the scene's shading model (default: the "
                   "scene's render.shading; phong for a mesh file)")
    r.add_argument("--compare", action="store_true", help="flat | Gouraud | Phong side by side (PNG only; "
                   "the default of a slide that reads best so)")
    r.add_argument("--turntable", type=int, metavar="N", help="an orbit of N frames as an animated .gif, .webp or "
                   ".png (APNG)")
    r.add_argument("--terms", action="store_true", help="ambient | diffuse | specular | emission (where there is "
                   "any) | sum, labelled, for the chosen --shading; .npy: the linear terms and the sum stacked, "
                   "float32 (K, H, W, 3)")
    r.add_argument("--profile", type=int, metavar="ROW", help="plot the intensity along pixel row ROW (0 the top) "
                   "in the three models, and its derivative (PNG only)")
    r.add_argument("--size", type=size_type, metavar="WxH", help="override the scene's size (default: the scene's "
                   "render.width x height; 512x512 for a mesh file)")
    add_normals_options(r)
    add_samples_option(r)
    add_illumination_option(r)
    r.add_argument("--backend", choices=BACKENDS, default="auto", help="GL backend (default auto: EGL, then OSMesa)")
    r.add_argument("--camera", type=int, metavar="N", help="render from the mesh file's camera N (glTF cameras on "
                   "nodes, from 0; a scene file says camera.from_file = N)")
    r.add_argument("--shadows", action="store_true", help="every directional, point and spot light casts shadows "
                   "(a scene file says shadows = true per light)")
    add_slide_options(r)
    add_set_option(r)
    add_exposure_options(r)
    v = sub.add_parser("view", help="open the interactive viewer (needs a display)")
    v.add_argument("input", help="a scene (.toml, .json), a mesh file or slide:NAME")
    v.add_argument("--shading", choices=SHADINGS, help="start with this shading model (default: the scene's; "
                   "phong for a mesh file)")
    v.add_argument("--size", type=size_type, metavar="WxH", help="window size (default 960x720)")
    add_samples_option(v)
    add_illumination_option(v)
    add_normals_options(v)
    add_set_option(v)
    add_exposure_options(v)
    sv = sub.add_parser("serve", help="the viewer in a browser: render here, show it in a web page")
    sv.add_argument("input", help="a scene (.toml, .json), a mesh file or slide:NAME")
    sv.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    sv.add_argument("--port", type=int, default=8765, help="port (default 8765; 0 picks a free one)")
    sv.add_argument("--size", type=size_type, metavar="WxH", help="frame size (default 960x540)")
    add_samples_option(sv)
    sv.add_argument("--shading", choices=SHADINGS, help="start with this shading model (default: the scene's; "
                    "phong for a mesh file)")
    add_illumination_option(sv)
    add_normals_options(sv)
    add_set_option(sv)
    add_exposure_options(sv)
    sv.add_argument("--backend", choices=BACKENDS, default="auto", help="GL backend (default auto: EGL, then OSMesa)")
    b = sub.add_parser("bench", help="run time against error of the three models, skips, host costs")
    b.add_argument("--quick", action="store_true", help="fewer sizes, meshes and frames (under a minute)")
    b.add_argument("-o", "--output", default="bench-results", help="output folder (default bench-results)")
    b.add_argument("--size", type=size_type, action="append", metavar="WxH", help="frame size; repeat for several "
                   "(default 512x512 and 1920x1080; --quick: 128x128)")
    b.add_argument("--frames", type=int, metavar="N", help="timed frames per variant (default 30, quick 5)")
    b.add_argument("--bunny", metavar="PATH", help="the Stanford bunny for the host-cost table (default: the "
                   "checkout's meshes/stanford-bunny.obj; without one the table is left out)")
    b.add_argument("--backend", choices=BACKENDS, default="auto", help="GL backend (default auto: EGL, then OSMesa)")
    bt = sub.add_parser("batch", help="render every job of a sweep manifest, resumably")
    bt.add_argument("manifest", help="a .toml or .json manifest")
    bt.add_argument("--workers", type=int, metavar="N", help="worker processes (default: the core count)")
    bt.add_argument("--executor", choices=("local", "dask"), default="local", help="local process pool or Dask "
                    "(default local)")
    bt.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://10.0.0.5:8786 "
                    "(default: a LocalCluster on this machine)")
    bt.add_argument("--force", action="store_true", help="redo every job, even those already done (only in a "
                    "batch output of the same manifest)")
    bt.add_argument("--max-jobs", type=int, metavar="N", default=MAX_JOBS, help="refuse a sweep of more jobs "
                    f"than N, before anything runs (default {MAX_JOBS:,})")
    bt.add_argument("--backend", choices=BACKENDS, default="auto", help="GL backend in each worker (default auto: "
                    "EGL, then OSMesa)")
    ex = sub.add_parser("explain", help="why a pixel has its value: every term of the formula there, in all three "
                        "models (the viewer's pixel inspector)")
    ex.add_argument("input", help="a scene (.toml, .json), a mesh file or slide:NAME (one of the course's slides)")
    ex.add_argument("--pixel", type=pixel_type, required=True, metavar="X,Y", help="the pixel, x from the left and y from "
                    "the top of the frame, from 0")
    ex.add_argument("--shading", choices=SHADINGS, help="the model shown first (default: the scene's); all three are "
                    "listed")
    ex.add_argument("--size", type=size_type, metavar="WxH", help="override the scene's size")
    ex.add_argument("--camera", type=int, metavar="N", help="the mesh file's camera N")
    ex.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ex.add_argument("--worksheet", action="store_true", help="an exercise sheet: the inputs, and the table with "
                    "its computed values left blank, then the answer key")
    ex.add_argument("--diagram", metavar="OUT.png", help="also write the chapter's figure at the point: N, L, R "
                    "and V in the plane of N and L with θ and α, for its first direct light facing the point (the "
                    "inspector's)")
    add_set_option(ex)
    add_exposure_options(ex)
    add_illumination_option(ex)
    ex.add_argument("--backend", choices=BACKENDS, default="auto", help="GL backend (default auto: EGL, then OSMesa)")
    add_normals_options(ex)
    sh = sub.add_parser("shader", help="print an assembled shader variant with its #line map, for writing a "
                        "technique")
    sh.add_argument("name", help="an entry program of shaders/ (phong.frag, probe.frag, ...) or a shading model "
                    f"({', '.join(SHADINGS)}) with --stage")
    sh.add_argument("--stage", choices=("vertex", "fragment"), help="a shading model's program (default fragment)")
    sh.add_argument("--define", type=define_type, action="append", default=[], metavar="K=V",
                    help="one of the variant's defines, as a variant key sets them (repeatable)")
    add_deck_parser(sub)
    sub.add_parser("doctor", help="show which GL backends work and the package versions")
    return p


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, ShadeviewWarning):  # one line in our words, not Python's file-and-line form
        print(f"shadeview: warning: {message}", file=sys.stderr)
    else:
        _python_show_warning(message, category, filename, lineno, file, line)


_python_show_warning = warnings.showwarning


def _terminate(signum, _frame):
    raise Terminated(signum)


def main(argv: list[str] | None = None) -> int:
    """Exit status (docs/reference/cli.md): 0 done, 1 what the command says (failed jobs, no working backend), 2
    bad input, 130 after Ctrl-C, 143 after SIGTERM (`serve` stops on either with 0)."""
    # A SIGTERM ends every command as a Ctrl-C does, through its finally clauses, where Python's default
    # would end the process on the spot (temporary files left, no word). Only where nobody set another.
    ours = threading.current_thread() is threading.main_thread() and \
        signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
    if ours:
        signal.signal(signal.SIGTERM, _terminate)
    try:
        return _main(argv)
    finally:
        if ours:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _main(argv: list[str] | None) -> int:
    warnings.showwarning = _show_warning
    # numpy's complaints from inside trimesh's parsers (a cast of a malformed number) are not the user's to
    # read: the file's fault comes out as our one error line, or the file renders.
    warnings.filterwarnings("ignore", category=RuntimeWarning, module=r"trimesh(\.|$)")
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:  # a bare `shadeview`: what it can do, and where to read more
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return COMMANDS[args.command](args)
    except ShadeviewError as exc:
        print(f"shadeview: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("shadeview: interrupted", file=sys.stderr)
        return 130
    except Terminated as exc:
        print("shadeview: terminated", file=sys.stderr)
        return 128 + exc.signum
    except BrokenPipeError:  # `shadeview doctor | head`: the reader left, which is not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
