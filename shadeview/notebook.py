"""shadeview in a Jupyter notebook: a scene shows itself inline, ``view`` puts the interactive viewer in a cell,
``controls`` puts sliders beside a picture, and ``compare``, ``terms`` and ``profile`` give the lesson's pictures.

``Scene._repr_png_`` renders through ``inline_png``: one headless ``Renderer``, made on the first picture and
kept for the kernel's life, so a notebook of many scenes compiles each program once; ``controls`` and the
lesson's pictures draw through the same one. ``view(scene)`` starts
the server of ``shadeview serve`` (``shadeview.web.server``: the same Host, token and Origin checks) on a
thread of the kernel and returns a ``View``, whose HTML is an iframe of the page with its token: the viewer's
keys and mouse work in the cell. The server stops with the kernel (a daemon thread, and ``atexit``), or at
``View.stop()``. ``controls(scene)`` writes each slider as a ``--set`` key (shadeview/io/overrides.py), so a
value the command line refuses is refused here by the same rule, in the same line.

This module imports neither GL, aiohttp nor ipywidgets until a picture, a viewer or the sliders are asked
for; a missing one is one line naming the extra that installs it (``INSTALL``).
"""

from __future__ import annotations

import asyncio
import atexit
import html
import importlib
import logging
import os
import threading

from shadeview.core.errors import ShadeviewError
from shadeview.model.scene import Scene

INLINE_MAX = 320  # the longest side of a scene's inline picture: a thumbnail, cheap on llvmpipe
VIEW_MAX = (800, 600)  # the viewer's largest frame in a cell, unless ``size`` says otherwise
# The notebook pages a local Jupyter serves (any port): the page may be framed there and nowhere else.
LOCAL_NOTEBOOKS = ("http://localhost:* http://127.0.0.1:* http://[::1]:* "
                   "https://localhost:* https://127.0.0.1:* https://[::1]:*")
START_TIMEOUT_S = 60.0  # making the GL context and binding the port; a cold llvmpipe takes a few seconds
CONTROLS_MAX = 512  # the longest side of the picture beside the sliders (a slider's redraw stays under 150 ms)
INSTALL = 'pip install ".[notebook]" in the shadeview checkout (or: pip install ipywidgets aiohttp)'

log = logging.getLogger("shadeview.notebook")

_inline_lock = threading.Lock()
_inline_renderer = None


def fit(width: int, height: int, box: tuple[int, int]) -> tuple[int, int]:
    """``width`` × ``height`` scaled down (never up) to fit ``box``, keeping its shape."""
    scale = min(1.0, box[0] / width, box[1] / height)
    return max(1, round(width * scale)), max(1, round(height * scale))


def requires(module: str, what: str):
    """``module`` imported, or a ShadeviewError naming ``what`` needs it and the notebook extra's install line
    (never a bare ModuleNotFoundError in a cell)."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ShadeviewError(f"{what} needs {module} ({exc}); {INSTALL}") from None


def renderer():
    """The kernel's one headless Renderer, made on first use; hold ``_inline_lock`` while drawing with it."""
    global _inline_renderer
    if _inline_renderer is None:
        from shadeview.gpu.renderer import Renderer

        _inline_renderer = Renderer()
        atexit.register(_inline_renderer.close)
    return _inline_renderer


def render_image(scene: Scene, shading: str | None = None):
    """``scene``'s picture, uint8 (H, W, 3), through the kept renderer."""
    with _inline_lock:  # one context, which one thread at a time may make current
        return renderer().render_image(scene, shading)


def inline_png(scene: Scene) -> bytes:
    """The scene's picture as PNG bytes, its longer side at most INLINE_MAX pixels."""
    from shadeview.io.writers import png_bytes

    w, h = fit(scene.render.width, scene.render.height, (INLINE_MAX, INLINE_MAX))
    return png_bytes(render_image(scene.with_overrides(width=w, height=h)))


def load(scene_or_path) -> Scene:
    """A scene as given, or read from a scene file, a mesh file or ``slide:NAME``."""
    if isinstance(scene_or_path, Scene):
        return scene_or_path
    from shadeview.lesson.slides import resolve

    return Scene.load(resolve(os.fspath(scene_or_path)))


class _LogLines:
    """The server's log lines (a tab connected, a message dropped) go to this module's logger: printed in a
    cell, they would land in whichever cell happens to be running."""

    def write(self, text: str) -> None:
        for line in text.splitlines():
            if line.strip():
                log.info(line)

    def flush(self) -> None:
        pass


class View:
    """A running viewer: ``url`` is the page with its token, ``_repr_html_`` an iframe of it."""

    def __init__(self, url: str, size: tuple[int, int], stop):
        self.url, self.size, self._stop = url, size, stop

    @property
    def port(self) -> int:
        from urllib.parse import urlsplit

        return urlsplit(self.url).port

    def _repr_html_(self) -> str:
        w, h = self.size
        # the page's padding, status lines and notices around the frame
        return (f'<iframe src="{html.escape(self.url)}" width="{w + 40}" height="{h + 130}" '
                f'style="border: 0" title="shadeview viewer"></iframe>')

    def __repr__(self) -> str:
        return f"<shadeview viewer at {self.url}>"

    @property
    def running(self) -> bool:
        return self._stop.thread.is_alive()

    def stop(self) -> None:
        """Stop the server and release its GL context now, rather than with the kernel."""
        self._stop()


def at_exit(stop) -> None:
    """Run ``stop`` at interpreter exit while thread pools still take work: the server's cleanup hands the GL
    context's release to its render thread. ``atexit`` runs too late for that (concurrent.futures has shut every
    pool by then: "cannot schedule new futures after shutdown"); threading's own exit hooks run before the pools'
    (in reverse order of registration, and concurrent.futures registered first, on import)."""
    register = getattr(threading, "_register_atexit", None)
    try:
        if register is not None:
            register(stop)
            return
    except RuntimeError:  # the interpreter is already exiting
        return
    atexit.register(stop)


def _drain(loop: asyncio.AbstractEventLoop) -> None:
    """Cancel the tasks ``serve`` left and let them finish, as asyncio.run does: a tab's frame pump, cancelled
    by its handler as the server shut down, would otherwise be destroyed pending when the loop closes, which
    prints "Task was destroyed but it is pending!" at exit."""
    try:
        pending = [t for t in asyncio.all_tasks(loop) if not t.done()]
        for task in pending:
            task.cancel()
        if pending:
            loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
    except (RuntimeError, KeyboardInterrupt):  # the loop is stopping or was interrupted again: leave it
        pass


class _Stopper:
    def __init__(self, loop: asyncio.AbstractEventLoop, event: asyncio.Event, thread: threading.Thread):
        self.loop, self.event, self.thread = loop, event, thread

    def __call__(self) -> None:
        if self.thread.is_alive():
            try:
                self.loop.call_soon_threadsafe(self.event.set)
            except RuntimeError:  # the loop is already closed
                pass
            self.thread.join(timeout=10)


def view(scene_or_path, *, size: tuple[int, int] | None = None, shading: str | None = None,
         host: str = "127.0.0.1", port: int = 0, backend: str = "auto",
         frame_ancestors: str = LOCAL_NOTEBOOKS) -> View:
    """Serve the viewer for a scene (or a scene or mesh file, or ``slide:NAME``) from this kernel.

    ``size`` is the frame (default: the scene's own, scaled to fit VIEW_MAX); ``port`` 0 takes a free one.
    ``frame_ancestors`` names the notebook pages that may frame the viewer (a CSP source list; local
    Jupyter servers by default); the token in the URL is what keeps everyone else out."""
    requires("aiohttp", "shadeview.notebook.view")
    from shadeview.model.settings import check_size
    from shadeview.web.server import RenderThread, Server, ServingLoop, start, url_for

    scene = load(scene_or_path)
    if size is None:
        size = fit(scene.render.width, scene.render.height, VIEW_MAX)
    size = check_size(size)  # before the GL: a (0, 0) frame would give a tab that closes after 0 frames
    if any(c in frame_ancestors for c in ";,\r\n"):
        raise ShadeviewError(f"frame_ancestors: a CSP source list, without ';' or ',': {frame_ancestors!r}")
    render = RenderThread(backend)
    try:
        if max(size) > render.max_size:
            raise ShadeviewError(f"size {size[0]}x{size[1]} exceeds this GL's maximum of {render.max_size} pixels")
        server = Server(scene, size=size, shading=shading, render=render, err=_LogLines(), host=host,
                        frame_ancestors=frame_ancestors)
    except BaseException:
        render.close()
        raise

    loop = ServingLoop()
    started = threading.Event()
    state: dict = {}

    async def serve() -> None:
        runner = await start(server, host, port)
        try:
            state["url"] = url_for(host, runner.addresses[0][1], server.token)
            state["stop"] = asyncio.Event()
            started.set()
            await state["stop"].wait()
        finally:
            await runner.cleanup()

    def run() -> None:
        asyncio.set_event_loop(loop)
        try:
            loop.run_until_complete(serve())
        except BaseException as exc:  # reported to view() if it happens before the URL is known
            state["error"] = exc
        finally:
            _drain(loop)
            render.close()
            loop.close()
            started.set()

    # A daemon thread: a kernel that exits (or restarts) does not wait for the server, and takes it along.
    thread = threading.Thread(target=run, name="shadeview-notebook-server", daemon=True)
    thread.start()
    if not started.wait(START_TIMEOUT_S) or "url" not in state:
        error = state.get("error")
        if isinstance(error, OSError):
            raise ShadeviewError(f"cannot listen on {host}:{port}: {error.strerror or error}") from None
        raise ShadeviewError(f"the viewer's server did not start: {error or 'timed out'}")
    stop = _Stopper(loop, state["stop"], thread)
    at_exit(stop)
    log.info("serving %s", state["url"])
    return View(state["url"], size, stop)


# --- the lesson's pictures, inline ------------------------------------------------------------------------------

def _prepared(scene_or_path, keys, size, box=None) -> Scene:
    """The scene loaded, with the ``--set`` ``keys`` applied, at ``size`` (default: its own, fitted to ``box``
    where one is given)."""
    from shadeview.io.overrides import apply

    scene = apply(load(scene_or_path), keys)
    if size is None and box is None:
        return scene
    w, h = size or fit(scene.render.width, scene.render.height, box)
    return scene.with_overrides(width=w, height=h)


def compare(scene_or_path, *, size: tuple[int, int] | None = None, keys=()):
    """Flat, Gouraud and Phong side by side, labelled (``render --compare``): a PIL image, which a cell shows.
    ``size`` is one panel's (default: the scene's, its longer side at most INLINE_MAX); ``keys`` are ``--set``
    keys applied first."""
    from shadeview.lesson.compare import compare_strip

    scene = _prepared(scene_or_path, keys, size, (INLINE_MAX, INLINE_MAX))
    with _inline_lock:
        return compare_strip(renderer(), scene)


def terms(scene_or_path, *, size: tuple[int, int] | None = None, shading: str | None = None, keys=()):
    """The ambient, diffuse, specular (and emission) terms and their sum, labelled (``render --terms``)."""
    from shadeview.lesson.terms import terms_strip

    scene = _prepared(scene_or_path, keys, size, (INLINE_MAX, INLINE_MAX))
    with _inline_lock:
        return terms_strip(renderer(), scene, shading)


def profile(scene_or_path, row: int, *, size: tuple[int, int] | None = None, keys=()):
    """The intensity along pixel ``row`` (0 the top) of the scene at its own size, in the three models, and its
    derivative (``render --profile ROW``); ``size`` is the plot's."""
    from PIL import Image

    from shadeview.lesson.profile import profile_picture

    scene = _prepared(scene_or_path, keys, None)
    if not 0 <= row < scene.render.height:
        raise ShadeviewError(f"profile: row {row} is outside the picture's rows 0 to {scene.render.height - 1}")
    with _inline_lock:
        return Image.fromarray(profile_picture(renderer(), scene, row, size))


# --- sliders ----------------------------------------------------------------------------------------------------

def _num(v: float) -> str:
    return f"{float(v):.10g}"  # a slider's 0.1 + 0.2 is written 0.3: what its label shows


def _rgb_key(base, v: float) -> str:
    """A colour set to ``v`` as a --set value: a grey as one number, a colour scaled so that its largest
    channel is ``v`` (the slider moves its brightness and keeps its hue)."""
    top = max(base)
    if top <= 0 or min(base) == top:
        return _num(v)
    return "[" + ", ".join(_num(c * v / top) for c in base) + "]"


class Controls:
    """Sliders beside a picture: each writes one ``--set`` key, and every change applies all the keys written so
    far to the scene as loaded (``io.overrides.apply``) and redraws. ``sliders`` by name (a key, or
    ``lights[N].attenuation.c``, ``.l``, ``.q``), ``image`` the picture (ipywidgets.Image, PNG), ``keys`` the
    ``--set`` keys in force, ``scene`` the scene they give, ``status`` a line: the keys, or why a value was
    refused (the picture then stays as it was)."""

    def __init__(self, scene: Scene, shading: str | None, continuous_update: bool):
        w = requires("ipywidgets", "shadeview.notebook.controls")
        self.base, self.scene, self.shading, self._continuous = scene, scene, shading, continuous_update
        self.sliders: dict = {}
        self._written: dict[str, str] = {}  # key -> its --set text, in the order first moved
        self._knobs: dict[str, tuple] = {}  # key -> (its slider names, the text of their values)
        rows = [w.HTML("<b>material</b>")]
        m = scene.objects[0].material or scene.material
        for k, label in (("ka", "ka"), ("kd", "kd"), ("ks", "ks")):
            base = getattr(m, k)
            rows.append(self._knob(w, f"material.{k}", [(label, max(base), 0.0, 1.0, 0.01)],
                                   lambda v, base=base: _rgb_key(base, v[0])))
        rows.append(self._knob(w, "material.shininess", [("n", m.shininess, 0.0, max(256.0, m.shininess), 1.0)],
                               lambda v: _num(v[0])))
        ambient = next((light.intensity for light in scene.lights if light.type == "ambient"), (0.0, 0.0, 0.0))
        rows.append(self._knob(w, "ambient", [("Ia", max(ambient), 0.0, max(1.0, max(ambient)), 0.01)],
                               lambda v: _rgb_key(ambient, v[0])))
        for i, light in enumerate(scene.lights):
            if light.type == "ambient":
                continue
            key = f"lights[{i}]"
            rows.append(w.HTML(f"<b>{key}: {light.type}</b>"))
            ip = light.intensity
            rows.append(self._knob(w, f"{key}.intensity", [("Ip", max(ip), 0.0, max(2.0, max(ip)), 0.01)],
                                   lambda v, ip=ip: _rgb_key(ip, v[0])))
            if light.type in ("point", "spot"):
                c, l, q = light.attenuation
                rows.append(self._knob(w, f"{key}.attenuation", [
                    ("c", c, 0.0, max(2.0, c), 0.01), ("l", l, 0.0, max(1.0, l), 0.01), ("q", q, 0.0, max(1.0, q), 0.01)],
                    lambda v: "[" + ", ".join(_num(x) for x in v) + "]"))
            if light.type == "spot":
                top = max(90.0, light.cutoff)
                for k, value, hi in (("cutoff", light.cutoff, top), ("inner", light.inner_deg, top),
                                     ("exponent", light.exponent, max(64.0, light.exponent))):
                    rows.append(self._knob(w, f"{key}.{k}", [(k, value, 0.0, hi, 0.5)], lambda v: _num(v[0])))
        self.image = w.Image(format="png")
        self.status = w.HTML()
        self.widget = w.VBox([w.HBox([self.image, w.VBox(rows)]), self.status])
        self.redraw()

    def _knob(self, w, key: str, parts, text):
        names = []
        for label, value, lo, hi, step in parts:
            name = key if len(parts) == 1 else f"{key}.{label}"
            slider = self.sliders[name] = w.FloatSlider(value=value, min=lo, max=hi, step=step, description=label,
                                                        readout_format=".3g", continuous_update=self._continuous)
            slider.observe(lambda _change, key=key: self._moved(key), names="value")
            names.append(name)
        self._knobs[key] = (names, text)
        return self.sliders[names[0]] if len(names) == 1 else w.HBox([self.sliders[n] for n in names])

    def _moved(self, key: str) -> None:
        names, text = self._knobs[key]
        self._written[key] = f"{key}={text([self.sliders[n].value for n in names])}"
        self.redraw()

    @property
    def keys(self) -> list[str]:
        """The ``--set`` keys in the order first moved, ``ambient`` last: in a scene without an ambient light it
        adds one at the head of the list, and each ``lights[N]`` means the scene's N-th as loaded."""
        return [t for k, t in self._written.items() if k != "ambient"] + (
            [self._written["ambient"]] if "ambient" in self._written else [])

    def redraw(self) -> bool:
        """Apply the keys and draw; False (and the reason in ``status``) where a value is refused."""
        from shadeview.io.overrides import apply
        from shadeview.io.writers import png_bytes

        try:
            scene = apply(self.base, self.keys)
        except ShadeviewError as exc:
            self.status.value = f"<span style='color: #b00'>{html.escape(str(exc))}</span>"
            return False
        self.scene = scene
        self.image.value = png_bytes(render_image(scene, self.shading))
        self.status.value = html.escape(" ".join(f"--set {k}" for k in self.keys) or "the scene as loaded")
        return True

    def _repr_mimebundle_(self, **kwargs):
        return self.widget._repr_mimebundle_(**kwargs)


def controls(scene_or_path, *, size: tuple[int, int] | None = None, shading: str | None = None,
             continuous_update: bool = False) -> Controls:
    """Sliders for ka, kd, ks and n, the ambient Ia, and each light's Ip, attenuation (c, l, q) and a spot's
    cone (cutoff, inner, exponent), beside the picture they redraw. ``size``: the picture's (default: the
    scene's, its longer side at most CONTROLS_MAX). ``continuous_update``: redraw while a slider is dragged, not
    only where it is let go (each redraw is a render; a kernel works through every one in turn)."""
    return Controls(_prepared(scene_or_path, (), size, (CONTROLS_MAX, CONTROLS_MAX)), shading, continuous_update)
