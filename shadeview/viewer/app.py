"""The viewer: state + window + the core renderer. It draws only when something changed."""

from __future__ import annotations

import contextlib
import os
import re
import signal
import sys
import threading
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from shadeview.core.errors import ShadeviewError, Terminated
from shadeview.gpu.renderer import Renderer
from shadeview.model.scene import Scene
from shadeview.model.shading_models import LABELS, NAMES as SHADINGS
from shadeview.gpu.shaderlib import shader_dir
from shadeview.io.writers import write_image
from shadeview.viewer.bindings import help_rows
from shadeview.viewer import inspector, params
from shadeview.viewer.drawing import DIVIDER, GIZMO, gizmo_parts, normal_lines, panels, scroll, world_lines
from shadeview.viewer.overlay import Overlay, help_layout, wrap
from shadeview.viewer.state import ERROR_S, MESSAGE_S, ViewerState, is_default_scene
from shadeview.viewer.window import Window

PANEL_STYLE = {"size": 12}
POLL_S = 0.5  # how often an idle viewer wakes to look for shader edits
HINT_S = 5.0  # the start-up hint's time on screen


@contextlib.contextmanager
def signals_end(state: ViewerState):
    """SIGINT and SIGTERM only clear ``state.running`` while the window is open, so the loop ends at its next turn
    (within POLL_S): raised where it lands, inside one of GLFW's callbacks, a KeyboardInterrupt is printed as
    "Exception ignored on calling ctypes callback function" and the window goes on. Yields the signals caught."""
    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():  # only the main thread may set handlers
        yield caught
        return

    def end(signum, _frame):
        caught.append(signum)
        state.running = False

    previous = {sig: signal.signal(sig, end) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield caught
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def ended(caught: list[int]) -> int:
    """The loop's exit status, 0, or the signal that ended it raised now that the window is closed: a Ctrl-C as
    KeyboardInterrupt, a SIGTERM as Terminated, which the command line turns into their one line each."""
    if caught:
        raise KeyboardInterrupt if caught[0] == signal.SIGINT else Terminated(caught[0])
    return 0


class Viewer:
    def __init__(self, scene: Scene, *, shading: str | None = None, size: tuple[int, int] = (960, 720),
                 headless: bool = False, watch_shaders: bool = True, shader_root=None, out=sys.stdout):
        self.state = ViewerState.for_scene(scene, shading)
        self.window = Window(size[0], size[1], "shadeview", self, headless=headless)
        # Live editing watches the folder the programs are read from: the checkout's
        # shaders/ in an editable install, site-packages otherwise.
        self.shader_root = Path(shader_root) if shader_root else shader_dir()
        self.renderer = Renderer(context=self.window.gl, shader_root=self.shader_root)
        self.renderer.programs.live = True  # the panel's changes set uniforms and compile nothing
        self.state.max_samples = self.renderer.max_samples
        self.state.samples = self.state.samples or self.renderer.samples_for(scene)  # U cycles from here
        self.overlay = Overlay(self.renderer)
        self.out = out
        self.fb_size = self.window.framebuffer_size
        self.dirty = True
        self.draws = 0  # for tests: frames actually drawn
        self.frame_ms: float | None = None
        self.inspection: inspector.Pick | None = None  # the inspector's pick in the last frame drawn
        self.figure_at: tuple | None = None  # (figure, x, y) of the chapter's figure in it, None where not drawn
        self.terms = inspector.TermPictures()
        self.profiles = inspector.Profiles()
        self._cursor: tuple[float, float] | None = None  # the last cursor position the window reported
        self.watch_shaders = watch_shaders
        self._shader_stamp = self._stamp()
        self._normals: tuple[int, float, int] | None = None  # (id of the mesh, length, count) of the overlay
        self.state.notify("H: help", HINT_S)

    # --- events from the window ----------------------------------------------

    def on_key(self, name: str) -> None:
        if self.state.press(name):
            self.dirty = True
            if self.state.follows_cursor and self._cursor is not None:  # I or J: pick where the cursor already is
                self.state.probe = self._cursor

    def on_drag(self, kind: str, p0, p1) -> None:
        if kind == "orbit":
            self.state.camera.orbit(p0, p1)
        elif kind == "light":
            self.state.drag_lights(p0, p1)
        else:
            w, h = self.fb_size
            self.state.camera.pan(p1[0] - p0[0], p1[1] - p0[1], aspect=w / max(h, 1))
        self.dirty = True

    def on_hover(self, cursor) -> None:
        """The cursor moved with no button held (or a button went down): the inspector's pixel and the profile's
        row follow it."""
        self._cursor = tuple(cursor)
        if self.state.follows_cursor and self.state.probe != self._cursor:
            self.state.probe = self._cursor
            self.dirty = True

    def on_scroll(self, notches: float, cursor=None) -> None:
        scroll(self.state, notches, cursor, self.fb_size)
        self.dirty = True

    def on_resize(self, width: int, height: int) -> None:
        self.fb_size = (width, height)
        self.dirty = True

    def on_drop(self, paths: list[str], replace: bool = False) -> None:
        """Dropped files join the scene as objects; with Shift held they replace it."""
        loaded, failed = [], []
        for path in paths:
            try:
                loaded.append((path, Scene.from_mesh(path)))
            except ShadeviewError as exc:
                failed.append(str(exc))
        if not loaded:
            self._notice(f"cannot load: {failed[0]}", ERROR_S)
            return
        objects = tuple(o for _, s in loaded for o in s.objects)
        base = self.state.base
        if replace and len(loaded) == 1:
            scene = loaded[0][1]
        else:
            keep = () if replace else base.objects
            scene = scene_of_objects(base, keep + objects, loaded[0][1].source if replace else base.source)
        self.state.replace_scene(scene)
        m = scene.merged_mesh
        names = ", ".join(os.path.basename(p) for p, _ in loaded)
        verb = "loaded" if replace or len(scene.objects) == len(objects) else "added"
        extra = f"; {len(failed)} could not be read: {failed[0]}" if failed else ""
        self.state.notify(f"{verb} {names}: {len(scene.objects)} object{'s' * (len(scene.objects) > 1)}, "
                          f"{m.n_faces:,} triangles, {len(m.positions):,} vertices{extra}",
                          ERROR_S if failed else MESSAGE_S)
        self.dirty = True

    def on_refresh(self) -> None:
        self.dirty = True

    # --- the loop ----------------------------------------------------------------

    def run(self) -> int:
        try:
            with signals_end(self.state) as caught:  # a Ctrl-C or SIGTERM ends the loop at its next turn
                while self.step():
                    pass
        finally:
            self.close()
        return ended(caught)

    def step(self, timeout: float = POLL_S) -> bool:
        """Wait for events (or the poll timeout), redraw if needed; False once the viewer should quit."""
        until = self.state.message_until
        if until is not None:  # wake once when the message is due to go, not before
            timeout = min(timeout, max(0.0, until - self.state.clock()))
        self.window.wait(timeout)
        if self.window.should_close:
            self.state.running = False
        if self.watch_shaders:
            self._check_shaders()
        if self.state.expire_message():
            self.dirty = True
        if self.state.lights_requested:
            self.state.lights_requested = False
            print(self.state.lights_toml(), file=self.out, flush=True)
            self.state.notify("lights printed to stdout as TOML")
            self.dirty = True
        if self.state.running and self.dirty:
            self.draw()
            if self.state.screenshot_requested:
                self.state.screenshot_requested = False
                try:
                    path = self.screenshot()
                    self.state.notify(f"saved {os.path.basename(path)}")
                except ShadeviewError as exc:  # a read-only folder must not end the session
                    self._notice(f"screenshot not saved: {exc}", ERROR_S)
                self.draw()  # the confirmation is on screen, never in the picture it confirms
            self.window.swap()
        return self.state.running

    def draw(self) -> None:
        w, h = self.fb_size
        if w == 0 or h == 0:  # minimised
            return
        t0 = time.perf_counter()
        st = self.state
        screen = self.renderer.ctx.screen
        shadings = SHADINGS if st.compare else (st.shading,)
        lines = self._world_lines()
        length, count = self.normal_lines_shown() if st.normals else (0.0, None)
        tiles = panels(w, len(shadings))
        scenes = [(st.scene(max(pw, 1), h), s) for (_, pw), s in zip(tiles, shadings)]
        self.inspection = (inspector.pick(self.renderer, st.probe, w, h, scenes, ortho=st.ortho, cull=st.cull)
                           if st.inspect else None)
        found = self.inspection.explanation if self.inspection is not None else None
        # U: the window's own samples were fixed when it was made, so MSAA draws off-screen and resolves.
        samples = self.renderer.samples_for(scenes[0][0])
        target = self.renderer.offscreen(w, h, samples) if samples > 1 else screen
        labels, pictures = [], []
        for i, (x, pw) in enumerate(tiles):
            if pw < 1:  # a window narrower than three pixels in compare mode
                continue
            scene, extra = scenes[i][0], ()
            picture = self.terms.get(self.renderer, scene, shadings[i], st.term_view) if st.term_view else None
            if picture is not None:  # V: one term alone, in place of the picture
                pictures.append((picture, x))
                continue
            if found is not None:
                extra, marks = inspector.arrows(found, shadings[i], st.base.bounds.radius)
                labels += inspector.screen_labels(marks, scene, pw, h, st.ortho, x)
            self.renderer.draw(scene, shadings[i], target, (x, 0, pw, h), cull=st.cull, wireframe=st.wireframe,
                               normals=length, max_normals=count, ortho=st.ortho, lines=lines + extra)
        if target is not screen:
            self.renderer.resolve(target, screen)
        scene = st.scene(w, h)
        if st.show_axes and w > 2 * GIZMO and h > GIZMO:
            self._draw_gizmo(scene, w, h)
        with self.renderer.current():
            screen.use()  # a term's pictures and the profile's were rendered into the renderer's own targets
            for picture, x in pictures:
                self.overlay.draw_image(picture, x, 0, (w, h))
            if st.term_view:
                self.overlay.draw_text([f"{inspector.TERM_KEYS[st.term_view]} (V: next)"], 8, 34 if st.compare else 8,
                                       (w, h))
            plot_top = h
            if st.profile and st.compare and h >= inspector.PROFILE_MIN_HEIGHT:  # J: the row, under the panels
                row = inspector.profile_row(st.probe, h)
                self.renderer.ctx.clear(*inspector.N_COLOR, 1.0, viewport=(0, h - 1 - row, w, 1))
                plot_top = h - inspector.profile_height(h)
                plot = self.profiles.plot(self.renderer, scenes[0][0], row, (w, h - plot_top))
                screen.use()  # the three models' pictures were rendered into the renderer's own target
                self.overlay.draw_image(plot, 0, plot_top, (w, h))
            if st.compare:
                for x, _ in panels(w, len(SHADINGS))[1:]:  # thin dividers between the panels (above the profile)
                    self.renderer.ctx.clear(*DIVIDER, 1.0, viewport=(x, h - plot_top, 1, plot_top))
                for (x, _), name in zip(panels(w, len(SHADINGS)), SHADINGS):
                    self.overlay.draw_text([LABELS[name]], x + 8, 8, (w, h))
            for text, lx, ly, rgb in labels:
                self.overlay.draw_text([text], lx, ly, (w, h), size=12, color=rgb, box=(0, 0, 0, 0))
            self.figure_at = None
            if self.inspection is not None:
                self.figure_at = _draw_inspection(self.overlay, self.inspection, shadings[self.inspection.panel],
                                                  plot_top, w, h)
            if st.show_panel:
                _draw_panel(self.overlay, st, w, h)
            if st.show_help:
                size, pages = help_layout(help_rows(), w - 16, h - 80)  # room below for a message line
                st.help_pages = len(pages)
                page = pages[min(st.help_page, len(pages) - 1)]
                if len(pages) > 1:
                    page = page[:-1] + [page[-1] + [("H", f"more ({st.help_page + 1} of {len(pages)})")]]
                x = 8
                for rows in page:
                    x += self.overlay.draw_text(rows, x, 40, (w, h), size=size)[0] + 8
            if st.message:
                error = st.message.startswith(("shader error", "cannot", "screenshot not"))
                text = wrap(st.message, w - 16 - (GIZMO if st.show_axes else 0))
                room = max(1, (h // 3) // 20)  # a third of the window at most; the start says the most
                text = text[:room - 1] + [text[room - 1] + " …"] if len(text) > room else text
                th = self.overlay.text_size(text)[1]
                self.overlay.draw_text(text, 8, h - th - 8, (w, h), color=(255, 120, 110) if error else (255,) * 3)
            self.renderer.ctx.finish()
        self.frame_ms = (time.perf_counter() - t0) * 1e3
        n = len(st.base.objects)
        shown = os.path.basename(st.base.source) if n == 1 else f"{n} objects"
        self.window.set_title(f"shadeview | {shown} | {st.status(self.frame_ms)}")
        self.dirty = False
        self.draws += 1

    def _world_lines(self) -> tuple:
        return world_lines(self.state)

    def normal_lines_shown(self) -> tuple[float, int]:
        """The vertex-normal overlay's line length and count for the mesh shown, computed once per mesh."""
        mesh = self.state.base.merged_mesh
        if self._normals is None or self._normals[0] != id(mesh):
            self._normals = (id(mesh), *normal_lines(mesh))
        return self._normals[1], self._normals[2]

    def _draw_gizmo(self, scene: Scene, w: int, h: int) -> None:
        viewport, segments, labels = gizmo_parts(self.state, w, h)
        for segment, color in segments:
            self.renderer.draw_screen_lines(scene, self.renderer.ctx.screen, viewport, segment, color)
        with self.renderer.current():
            for text, x, y, rgb in labels:
                self.overlay.draw_text([text], x, y, (w, h), size=11, color=rgb, box=(0, 0, 0, 0))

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
            print(f"shadeview: shader error, keeping the last good program: {' '.join(str(exc).split())}",
                  file=sys.stderr, flush=True)
            self.state.notify(shader_error_text(str(exc)), None)  # stays until fixed or dismissed
            self.dirty = True
            return
        self.state.notify("shaders reloaded")
        self.dirty = True

    def _notice(self, text: str, seconds: float) -> None:
        line = " ".join(text.split())
        print(f"shadeview: {line}", file=sys.stderr, flush=True)
        self.state.notify(line, seconds)
        self.dirty = True


_GLSL_ERROR = re.compile(r"(\S+\.(?:glsl|vert|frag)):(\d+)(?:\(\d+\))?: (error|warning): (.*?)"
                         r"(?=\s+\S+\.(?:glsl|vert|frag):\d+(?:\(\d+\))?: (?:error|warning):|$)", re.S)


def shader_error_text(text: str) -> str:
    """A compile log as the lines a person needs: each error's file, line and reason, nothing of the
    compiler's banner. A text with no such line (a missing file) is kept whole."""
    text = " ".join(text.split())
    found = _GLSL_ERROR.findall(text)
    if not found:
        return f"shader error: {text} (the last good program stays in use)"
    where: dict[tuple[str, str], list[str]] = {}  # one place, all it says: a bad line often gives three errors
    for name, line, kind, reason in found:
        if kind == "error":
            where.setdefault((name, line), []).append(reason.strip())
    parts = [f"{name} line {line}: {'; '.join(reasons)}" for (name, line), reasons in where.items()]
    return "shader error: " + "; ".join(parts or [text]) + " (the last good program stays in use)"


def _draw_inspection(overlay: Overlay, pick: inspector.Pick, shown: str, plot_top: int, w: int, h: int):
    """The inspector's panel above the profile (or the bottom), and the chapter's figure beside it: returns
    (figure, x, y) of the figure drawn, None where there is none or no room."""
    rows = inspector.panel_lines(pick, shown)
    tw, th = overlay.text_size(rows, **inspector.PANEL_TEXT)
    top = max(40, plot_top - th - 40)
    overlay.draw_text(rows, 8, top, (w, h), **inspector.PANEL_TEXT)
    fig = inspector.figure(pick, shown)
    if fig is None:
        return None
    at = _draw_figure(overlay, inspector.figure_picture(fig), tw, top, th, w, h)
    return None if at is None else (fig, *at)


def _draw_figure(overlay: Overlay, image, tw: int, top: int, th: int, w: int, h: int) -> tuple[int, int] | None:
    """The chapter's figure beside the inspector's panel (its bottom on the panel's), else above the panel,
    else nowhere: a window too small for both keeps the numbers. Returns where its top left went."""
    fh, fw = image.shape[:2]
    if 8 + tw + 8 + fw <= w - 8 and top + th - fh >= 40:
        at = (8 + tw + 8, top + th - fh)
    elif fw <= w - 16 and top - fh - 6 >= 40:
        at = (8, top - fh - 6)
    else:
        return None
    overlay.draw_image(image, *at, (w, h))
    return at


def _draw_panel(overlay: Overlay, st: ViewerState, w: int, h: int) -> None:
    """The parameter panel (0) in the top right corner, under the compare labels."""
    rows = params.panel_lines(st)
    width = overlay.text_size(rows, **PANEL_STYLE)[0]
    overlay.draw_text(rows, max(8, w - width - 8), 40, (w, h), **PANEL_STYLE)


def scene_of_objects(base: Scene, objects: tuple, source: str) -> Scene:
    """``base`` with these objects, framed anew; a bare file's headlight pair placed for the new framing."""
    from shadeview.model.scene import bounds_of, default_camera, default_lights

    bounds = bounds_of(objects)
    camera = default_camera(bounds, base.render, fov=base.camera.fov)
    lights = default_lights(bounds, camera) if is_default_scene(base) else base.lights
    return base.replace(objects=objects, camera=camera, lights=lights, source=source)


def _screenshot_name() -> str:
    stem = datetime.now().strftime("shadeview-%Y%m%d-%H%M%S")
    path, n = f"{stem}.png", 1
    while os.path.exists(path):
        n += 1
        path = f"{stem}-{n}.png"
    return path
