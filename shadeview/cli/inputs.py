"""What a command opens: a scene file, a mesh file or ``slide:NAME``, with ``--set``, ``--exposure``,
``--tone-map``, ``--shadows`` and ``--camera`` applied, and the progress line of a slow load."""

from __future__ import annotations

import dataclasses
import os
import sys

from shadeview.core.errors import ShadeviewError


def file_camera(args):
    from shadeview.model import schema
    from shadeview.io.scene_file import file_camera

    if os.path.splitext(args.input)[1].lower() in (".toml", ".json"):
        raise ShadeviewError("--camera applies to a mesh file; a scene file says camera.from_file = N")
    if args.camera < 0:
        raise ShadeviewError(f"--camera: a camera's number is 0 or more, got {args.camera}")
    try:
        return file_camera(args.input, args.camera, "--camera")
    except schema.Invalid as exc:
        raise ShadeviewError(str(exc)) from None


def load_input(args):
    scene = load_scene(args)
    if getattr(args, "set", None):
        from shadeview.io.overrides import apply

        scene = apply(scene, args.set)
    exposure, tone_map = getattr(args, "exposure", None), getattr(args, "tone_map", None)
    if exposure is not None or tone_map is not None:
        render = scene.render
        scene = scene.replace(render=dataclasses.replace(render, exposure=render.exposure if exposure is None else exposure,
                                                         tone_map=tone_map or render.tone_map))
    if getattr(args, "illumination", None):
        scene = scene.with_illumination(args.illumination)
    if getattr(args, "shadows", False):
        scene = scene.replace(lights=tuple(dataclasses.replace(light, shadows=True) if light.type != "ambient" else light
                                           for light in scene.lights))
    return scene


def load_scene(args):
    from shadeview.model.scene import Scene
    from shadeview.lesson.slides import resolve

    args.input = resolve(args.input)  # slide:NAME is the slide's file from here on, --camera's check included
    suffix = os.path.splitext(args.input)[1].lower()
    if suffix in (".toml", ".json"):
        if args.normals or getattr(args, "crease", None) is not None:
            raise ShadeviewError("--normals and --crease apply to a bare mesh file; a scene sets mesh.normals "
                                 "and mesh.crease")
        with LoadProgress(args.input):
            return Scene.load(args.input)
    with LoadProgress(args.input):
        crease = getattr(args, "crease", None)
        return Scene.from_mesh(args.input, normals=args.normals or "auto", crease="auto" if crease is None else crease)


class LoadProgress:
    """A load that outlasts a second says so on stderr: what, how big, how long so far.

    Quick loads print nothing. On a terminal the line counts the seconds; in a
    log it is written when the second passes and when the load ends.
    SHADEVIEW_PROGRESS_AFTER changes the second (the tests set 0).
    """

    def __init__(self, path: str, stream=None):
        self.path, self.stream = path, stream or sys.stderr
        try:
            self.after = float(os.environ.get("SHADEVIEW_PROGRESS_AFTER", "1"))
        except ValueError:
            self.after = 1.0
        self.shown = False

    def _line(self, elapsed: float) -> str:
        try:
            size = f" ({os.path.getsize(self.path) / 1e6:,.0f} MB)"
        except OSError:
            size = ""
        return f"loading {os.path.basename(self.path)}{size}: {elapsed:.0f} s"

    def _watch(self) -> None:
        import time

        if self._done.wait(self.after):
            return
        tty = self.stream.isatty()
        self.shown = True
        while True:
            self.stream.write(("\r" if tty else "") + self._line(time.perf_counter() - self._start) + ("" if tty else "\n"))
            self.stream.flush()
            if not tty or self._done.wait(0.5):
                return

    def __enter__(self):
        import threading
        import time

        self._start = time.perf_counter()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, kind, exc, tb):
        import time

        self._done.set()
        self._thread.join()
        if self.shown:
            tty = self.stream.isatty()
            if kind is None:
                elapsed = time.perf_counter() - self._start
                start = "\r" if tty else ""
                self.stream.write(f"{start}loaded {os.path.basename(self.path)} in {elapsed:.1f} s\n")
            elif tty:
                self.stream.write("\r\033[K")  # the error that follows is the one line left
            self.stream.flush()
        return False
