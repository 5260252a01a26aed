"""The viewer: state + window + the core renderer. It draws only when something changed."""

from __future__ import annotations

import os
import sys
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from ..compare import LABELS
from ..errors import ShadeviewError
from ..renderer import Renderer
from ..scene import SHADINGS, Scene
from ..shaderlib import shader_dir
from ..writers import write_image
from .bindings import help_lines
from .overlay import Overlay
from .state import ViewerState
from .window import Window

POLL_S = 0.5  # how often an idle viewer wakes to look for shader edits
NORMAL_LENGTH = 0.08  # vertex-normal lines, in bounding radii


class Viewer:
    def __init__(self, scene: Scene, *, shading: str | None = None, size: tuple[int, int] = (960, 720),
                 headless: bool = False, watch_shaders: bool = True, shader_root=None, out=sys.stdout):
        self.state = ViewerState.for_scene(scene, shading)
        self.window = Window(size[0], size[1], "shadeview", self, headless=headless)
        # Live editing watches the folder the programs are read from: the checkout's
        # shaders/ in an editable install, site-packages otherwise.
        self.shader_root = Path(shader_root) if shader_root else shader_dir()
        self.renderer = Renderer(context=self.window.gl, shader_root=self.shader_root)
        self.overlay = Overlay(self.renderer)
        self.out = out
        self.fb_size = self.window.framebuffer_size
        self.dirty = True
        self.draws = 0  # for tests: frames actually drawn
        self.frame_ms: float | None = None
        self.watch_shaders = watch_shaders
        self._shader_stamp = self._stamp()

    # --- events from the window ----------------------------------------------

    def on_key(self, name: str) -> None:
        if self.state.press(name):
            self.dirty = True

    def on_drag(self, kind: str, p0, p1) -> None:
        if kind == "orbit":
            self.state.camera.orbit(p0, p1)
        else:
            w, h = self.fb_size
            self.state.camera.pan(p1[0] - p0[0], p1[1] - p0[1], aspect=w / max(h, 1))
        self.dirty = True

    def on_scroll(self, notches: float) -> None:
        self.state.camera.zoom(notches)
        self.dirty = True

    def on_resize(self, width: int, height: int) -> None:
        self.fb_size = (width, height)
        self.dirty = True

    def on_drop(self, paths: list[str]) -> None:
        try:
            scene = Scene.from_mesh(paths[0])
        except ShadeviewError as exc:
            self._notice(f"cannot load: {exc}")
            return
        self.state.replace_scene(scene)
        self.state.message = ""
        self.dirty = True

    def on_refresh(self) -> None:
        self.dirty = True

    # --- the loop ----------------------------------------------------------------

    def run(self) -> int:
        try:
            while self.step():
                pass
        finally:
            self.close()
        return 0

    def step(self, timeout: float = POLL_S) -> bool:
        """Wait for events (or the poll timeout), redraw if needed; False once the viewer should quit."""
        self.window.wait(timeout)
        if self.window.should_close:
            self.state.running = False
        if self.watch_shaders:
            self._check_shaders()
        if self.state.running and self.dirty:
            self.draw()
            if self.state.screenshot_requested:
                self.state.screenshot_requested = False
                try:
                    self.screenshot()
                except ShadeviewError as exc:  # a read-only folder must not end the session
                    self._notice(f"screenshot not saved: {exc}")
            self.window.swap()
        return self.state.running

    def draw(self) -> None:
        w, h = self.fb_size
        if w == 0 or h == 0:  # minimised
            return
        t0 = time.perf_counter()
        screen = self.renderer.ctx.screen
        shadings = SHADINGS if self.state.compare else (self.state.shading,)
        for i, (x, pw) in enumerate(panels(w, len(shadings))):
            if pw < 1:  # a window narrower than three pixels in compare mode
                continue
            scene = self.state.scene(pw, h)
            self.renderer.draw(scene, shadings[i], screen, (x, 0, pw, h), cull=self.state.cull,
                               wireframe=self.state.wireframe,
                               normals=NORMAL_LENGTH * scene.mesh.radius if self.state.normals else 0.0)
        with self.renderer.current():
            if self.state.compare:
                for (x, _), name in zip(panels(w, 3), SHADINGS):
                    self.overlay.draw_text([LABELS[name]], x + 8, 8, (w, h))
            if self.state.show_help:
                self.overlay.draw_text(help_lines(), 8, 40, (w, h))
            if self.state.message:
                self.overlay.draw_text([self.state.message[:160]], 8, h - 40, (w, h), color=(255, 120, 110))
            self.renderer.ctx.finish()
        self.frame_ms = (time.perf_counter() - t0) * 1e3
        self.window.set_title(f"shadeview | {self.state.status(self.frame_ms)}")
        self.dirty = False
        self.draws += 1

    def read_screen(self) -> np.ndarray:
        """What the window shows: uint8 (H, W, 3), row 0 at the top, at framebuffer resolution."""
        w, h = self.fb_size
        with self.renderer.current():
            data = self.renderer.ctx.screen.read(viewport=(0, 0, w, h), components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1].copy()

    def screenshot(self, path: str | None = None) -> str:
        path = path or _screenshot_name()
        write_image(path, self.read_screen().astype(np.float32) / 255.0)
        print(os.path.abspath(path), file=self.out, flush=True)
        return path

    def close(self) -> None:
        if getattr(self, "renderer", None) is not None:
            with self.renderer.current():
                self.overlay.release()
            self.renderer.close()
            self.window.close()
            self.renderer = None

    # --- live shader reload --------------------------------------------------------

    def _stamp(self):
        stamp = {}
        for p in self.shader_root.iterdir():
            if p.suffix in (".glsl", ".vert", ".frag"):
                try:
                    stamp[p.name] = p.stat().st_mtime_ns
                except FileNotFoundError:  # an editor's atomic save, between listing and stat
                    pass
        return stamp

    def _check_shaders(self) -> None:
        stamp = self._stamp()
        if stamp == self._shader_stamp:
            return
        self._shader_stamp = stamp
        try:
            self.renderer.reload_shaders()
            with self.renderer.current():
                self.overlay.forget_programs()
        except ShadeviewError as exc:
            self._notice(f"shader error, keeping the last good program: {exc}")
            return
        self.state.message = ""
        self.dirty = True

    def _notice(self, text: str) -> None:
        line = " ".join(text.split())
        print(f"shadeview: {line}", file=sys.stderr, flush=True)
        self.state.message = line
        self.dirty = True


def panels(width: int, count: int) -> list[tuple[int, int]]:
    """(x, width) of ``count`` side-by-side viewports that tile ``width`` exactly."""
    edges = [round(i * width / count) for i in range(count + 1)]
    return [(edges[i], edges[i + 1] - edges[i]) for i in range(count)]


def _screenshot_name() -> str:
    stem = datetime.now().strftime("shadeview-%Y%m%d-%H%M%S")
    path, n = f"{stem}.png", 1
    while os.path.exists(path):
        n += 1
        path = f"{stem}-{n}.png"
    return path
