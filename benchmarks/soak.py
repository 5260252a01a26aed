"""A soak of `shadeview serve`: does anything grow while it is kept busy for half an hour?

One process: the server (``shadeview.web.server``: its RenderThread, and one ``Server`` per scene on the same
event loop, as `shadeview serve` starts them) on a thread of its own, and the clients on the main thread. Tabs
are WebSocket clients that speak the page's protocol (the token in the URL, an acknowledgement for every
frame); each in turn connects to one of the scenes, then orbits, presses keys (shading, compare, wireframe,
shadows, samples, background, lights, the inspector and its probes, the terms), sends --set lines, zooms or
floods, and leaves: a clean close, Q, or a dropped socket. A probe tab stays the whole run, pressing G and P
alternately, and times each key's exact frame. Meanwhile MESHES scenes (the first PRELUDE before the clock
starts, to fill the caches), each with a mesh and textures of its
own (a colour picture and a normal map), are drawn through the server's one ``Renderer``, on its
render thread, between the tabs' frames.

Every SAMPLE_S (60 s) it records the process's RSS, open file descriptors (/proc/self/fd) and threads; the GL
objects the context holds, counted by the GL itself (``glIsBuffer``, ``glIsTexture``, ``glIsProgram``,
``glIsFramebuffer``, ``glIsRenderbuffer``, ``glIsVertexArray`` over every name up to the next one the GL would
hand out, so an object dropped by Python without its release is counted too); the Renderer's cache sizes
(``gpu.resources``' meshes and textures, ``gpu.programs``' programs, the render targets, each mesh's vertex
arrays and instance buffers, the terms' pictures) and the tabs open; and the probe tab's frame p95 over the
minute. Clients share the process, so their sockets and memory are in RSS and the descriptors too: they come
and go with the tabs.

    python benchmarks/soak.py                 # ~31 min: writes benchmarks/soak.json, soak.md, soak.png
    python benchmarks/soak.py --minutes 2     # a quick look (the verdict needs a few samples past warm-up)

Verdict (``verdict``): after WARM_UP of the run, each series' median over the last third must stay within
SLACK of its maximum over the first third (relative, at least an absolute floor per series); and the probe's frame
p95 at the end (the median of the last third's minutes) within P95_RATIO of the start (the first third's).
tests/test_soak.py runs the same code for 20 s and fails where a count grows.
"""

from __future__ import annotations

import argparse
import asyncio
import ctypes
import gc
import json
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
MESHES_DIR = HERE.parent / "meshes"
MINUTES = 30.0
SAMPLE_S = 60.0
MESHES = 1000
SIZE = (320, 240)
PRELUDE = 40  # meshes drawn before the clock starts: 80 textures, past the texture cache's 64
CHURN_TABS = 3  # tabs connected at once besides the probe tab, each leaving and coming back in turn
WARM_UP = 0.1  # of the run: first compiles, first allocations of Python's and llvmpipe's pools
P95_RATIO = 1.2
# Growth allowed from the plateau (the maximum over the first third past the warm-up) to the last third's
# median: relative, and at least an absolute floor. The floors are for what moves with the moment a sample is
# taken: which tabs are open, what they show, which meshes the cache holds.
SLACK = 0.10
# Buffers and vertex arrays move most: each cached mesh holds those of the layouts drawn from it lately
# (smooth, flat, overlays), and which meshes are cached changes with the tabs' visits (a scene of eleven).
COUNT_FLOOR = 8  # every other GL object count and cache size
# Shaders are two a program (moderngl keeps both attached until the program goes): the programs' floor twice
# (a 20-second soak on a loaded machine still compiles variants in its last third: 52 to 61 shaders once).
FLOORS = {"rss_mb": 40.0, "fds": 12, "threads": 4, "log_lines_per_s": 5.0, "gl_buffers": 24,
          "gl_vertex_arrays": 24, "mesh_vertex_arrays": 24, "moderngl_alive": 24, "gl_shaders": 2 * COUNT_FLOOR}
NOT_COUNTS = ("t", "sample", "probe_p95_ms", "probe_render_p95_ms", "probe_frames", "tab_frames", "tabs_opened",
              "meshes_fed", "log_lines", "tracebacks")

KEYS_CYCLE = (  # one tab's visit each: (scene index, actions, how it leaves)
    (0, [("orbit", 3.0), ("keys", ["TAB", "TAB", "TAB"])], "close"),
    (1, [("keys", ["C"]), ("orbit", 2.0), ("keys", ["C", "W", "W"])], "quit"),
    (2, [("flood", 2.0)], "abort"),
    (1, [("keys", ["Y"]), ("orbit", 1.5), ("keys", ["Y", "U", "U", "U"]),
         ("sets", ["material.kd=[0.6, 0.3, 0.2]", "material.shininess=64", "material.kd=[0.2, 0.5, 0.7]"])], "close"),
    (0, [("keys", ["I"]), ("probe", 2.0), ("keys", ["I", "K", "K", "K", "O", "O"])], "abort"),
    (2, [("zoom", 1.0), ("keys", ["L", "L", "L", "E", "E", "M", "M", "V", "V", "X", "X", "B", "B"])], "close"),
    (2, [("keys", ["Y"]), ("orbit", 1.5), ("keys", ["N", "N", "Y"])], "quit"),
)


# --- what runs on the render thread --------------------------------------------------------------------

class GLCensus:
    """The objects the current context holds, by the GL's own glIs* over every name it has handed out. Names
    are probed with a glGen* (or glCreateProgram) just freed: GL hands out names upward, so every live
    object's name lies below the probe's."""

    KINDS = (("buffers", "Buffer"), ("textures", "Texture"), ("framebuffers", "Framebuffer"),
             ("renderbuffers", "Renderbuffer"), ("vertex_arrays", "VertexArray"))

    def __init__(self):
        egl = ctypes.CDLL("libEGL.so.1")
        egl.eglGetProcAddress.restype = ctypes.c_void_p
        egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]

        def fn(name, restype, *args):
            address = egl.eglGetProcAddress(name.encode())
            if not address:
                raise RuntimeError(f"soak: the GL has no {name}")
            return ctypes.CFUNCTYPE(restype, *args)(address)

        names = ctypes.POINTER(ctypes.c_uint)
        self.kinds = {kind: (fn(f"glIs{gl}", ctypes.c_ubyte, ctypes.c_uint),
                             fn(f"glGen{gl}s", None, ctypes.c_int, names),
                             fn(f"glDelete{gl}s", None, ctypes.c_int, names)) for kind, gl in self.KINDS}
        self.is_program = fn("glIsProgram", ctypes.c_ubyte, ctypes.c_uint)
        self.is_shader = fn("glIsShader", ctypes.c_ubyte, ctypes.c_uint)
        self.create_program = fn("glCreateProgram", ctypes.c_uint)
        self.delete_program = fn("glDeleteProgram", None, ctypes.c_uint)
        self.top: dict[str, int] = {}

    def _next(self, kind: str) -> int:
        if kind == "programs":
            name = self.create_program()
            self.delete_program(name)
            return name
        _, gen, delete = self.kinds[kind]
        name = ctypes.c_uint(0)
        gen(1, ctypes.byref(name))
        delete(1, ctypes.byref(name))
        return name.value

    def count(self) -> dict[str, int]:
        out = {}
        for kind in [k for k, _ in self.KINDS] + ["programs"]:
            top = self.top[kind] = max(self.top.get(kind, 0), self._next(kind))
            if kind == "programs":  # programs and shaders share their names
                out["programs"] = sum(self.is_program(i) for i in range(1, top + 1))
                out["shaders"] = sum(self.is_shader(i) for i in range(1, top + 1))
            else:
                out[kind] = sum(self.kinds[kind][0](i) for i in range(1, top + 1))
        return out


def cache_sizes(renderer, composer) -> dict[str, int]:
    """Every cache of the Renderer that holds GL objects, and the composer's pictures: its entries now."""
    res = renderer._resources
    meshes = list(res.meshes.values())
    return {"cached_meshes": len(res.meshes), "cached_textures": len(res.textures),
            "cached_programs": len(renderer.programs._programs), "render_targets": len(renderer._targets.fbos),
            "mesh_vertex_arrays": sum(len(m._vaos) for m in meshes),
            "mesh_instance_sets": sum(len(m._instances) for m in meshes),
            "term_pictures": len(composer.terms._kept)}


def census(renderer, composer, counter: GLCensus) -> dict[str, int]:
    with renderer.current():
        gl = counter.count()
    return {**{f"gl_{k}": v for k, v in gl.items()}, **cache_sizes(renderer, composer)}


def fed_scene(i: int):
    """The i-th of the meshes drawn through the Renderer: a sphere of its own tessellation, squashed its own
    way, with a colour picture and a normal map of its own (their sizes and texels), in one of the models."""
    from shadeview import AmbientLight, Camera, Object, PointLight, RenderSettings, Scene, make_primitive
    from shadeview.model.texture import Texture

    rng = np.random.default_rng(i)
    mesh = make_primitive("uvsphere", segments=6 + i % 23, rings=3 + i % 11)
    mesh = mesh.transformed(np.diag([1.0, 0.6 + 0.4 * rng.random(), 1.0, 1.0]))
    h, w = (int(v) for v in rng.integers(4, 65, 2))
    picture = Texture(rng.integers(0, 256, (h, w, 3), dtype=np.uint8))
    bumps = rng.integers(-20, 21, (8, 8, 3)) + np.array([128, 128, 235])
    normal_map = Texture(bumps.clip(0, 255).astype(np.uint8))
    return Scene(objects=(Object(mesh, texture=picture, normal_map=normal_map),),
                 lights=(AmbientLight((0.2, 0.2, 0.2)), PointLight((2.0, 3.0, 4.0), (0.8, 0.8, 0.8))),
                 camera=Camera(eye=(0.0, 0.5, 3.0), target=(0.0, 0.0, 0.0), fov=45),
                 render=RenderSettings(width=48, height=48, shading=("phong", "gouraud", "flat")[i % 3]))


# --- the server, on a thread of its own -------------------------------------------------------------------

class LogSink:
    """The servers' log: every line counted; tracebacks counted; the last lines kept."""

    def __init__(self):
        self.lines, self.tracebacks, self.tail = 0, 0, []
        self._lock = threading.Lock()

    def write(self, text: str) -> None:
        with self._lock:
            for line in text.splitlines():
                if not line.strip():
                    continue
                self.lines += 1
                self.tracebacks += "Traceback" in line
                self.tail = (self.tail + [line])[-20:]

    def flush(self) -> None:
        pass


def soak_scenes(small: bool):
    """Three scenes a tab may visit: a scanned mesh, a textured sphere under a shadow-casting spot, and a
    scene of eleven objects (some sharing a mesh, so drawn instanced)."""
    from shadeview import (AmbientLight, Camera, DirectionalLight, Object, PointLight, RenderSettings, Scene,
                           SpotLight, make_primitive)
    from shadeview.model.texture import Texture

    first = Scene.from_mesh(MESHES_DIR / ("suzanne.obj" if small else "stanford-bunny.obj"))
    rng = np.random.default_rng(0)
    sphere = make_primitive("uvsphere", segments=32, rings=16)
    ground = make_primitive("plane", subdivisions=2, size=4.0).transformed(
        np.array([[1, 0, 0, 0], [0, 0, 1, -1.1], [0, -1, 0, 0], [0, 0, 0, 1.0]]))
    picture = Texture(rng.integers(0, 256, (64, 64, 3), dtype=np.uint8))
    spot = SpotLight((1.5, 3.0, 2.0), (-0.4, -1.0, -0.5), (0.9, 0.9, 0.9), cutoff=40, shadows=True)
    textured = Scene(objects=(Object(sphere, texture=picture), Object(ground)),
                     lights=(AmbientLight((0.15, 0.15, 0.15)), spot, PointLight((-2.0, 1.0, 2.0), (0.4, 0.4, 0.4))),
                     camera=Camera(eye=(0.0, 1.0, 4.0), target=(0.0, -0.2, 0.0), fov=45),
                     render=RenderSettings(shading="phong"))
    torus, cube = make_primitive("torus", segments=24, rings=12), make_primitive("cube")
    objects = []
    for k in range(11):
        move = np.eye(4)
        move[:3, 3] = (k % 4 - 1.5) * 1.2, (k // 4 - 1) * 1.2, 0.0
        objects.append(Object((torus if k % 2 else cube).transformed(move)))
    lights = (AmbientLight((0.2, 0.2, 0.2)), DirectionalLight((-1.0, -1.0, -1.0), (0.7, 0.7, 0.7)),
              PointLight((0.0, 2.0, 3.0), (0.5, 0.5, 0.5)))
    many = Scene(objects=tuple(objects), lights=lights,
                 camera=Camera(eye=(0.0, 0.0, 8.0), target=(0.0, 0.0, 0.0), fov=50))
    return [first, textured, many]


class ServerThread:
    """The servers of ``scenes`` on one event loop and one RenderThread, as `shadeview serve` runs one."""

    def __init__(self, scenes, size):
        from shadeview.web import server as web

        self.log = LogSink()
        self.render = web.RenderThread("egl")
        self.servers = [web.Server(s, size=size, shading=None, render=self.render, err=self.log) for s in scenes]
        self.loop = asyncio.new_event_loop()
        self._runners = []
        ready = threading.Event()
        self.thread = threading.Thread(target=self._serve, args=(ready,), name="soak-server", daemon=True)
        self.thread.start()
        ready.wait(60)
        self.urls = [(f"http://127.0.0.1:{r.addresses[0][1]}", s.token) for r, s in zip(self._runners, self.servers)]
        self.counter = self.on_render(GLCensus)

    def _serve(self, ready: threading.Event) -> None:
        from shadeview.web import server as web

        asyncio.set_event_loop(self.loop)

        async def up():
            for s in self.servers:
                self._runners.append(await web.start(s, "127.0.0.1", 0))
            ready.set()

        self.loop.run_until_complete(up())
        self.loop.run_forever()

    def on_render(self, fn, *args):
        """``fn`` on the render thread, as a tab's frame is drawn: queued behind the frames before it."""
        return self.render._pool.submit(fn, *args).result()

    def census(self) -> dict[str, int]:
        out = self.on_render(census, self.render.renderer, self.render.composer, self.counter)
        out["tabs_open"] = sum(len(s.sockets) for s in self.servers)
        return out

    def stop(self) -> None:
        async def down():
            await asyncio.gather(*(r.cleanup() for r in self._runners))

        asyncio.run_coroutine_threadsafe(down(), self.loop).result(60)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(30)
        self.loop.close()
        self.render.close()


# --- the tabs ----------------------------------------------------------------------------------------------

class Tab:
    """One page: acknowledges every frame it gets and records each frame's render_ms."""

    def __init__(self, ws, stats: dict):
        self.ws, self.stats, self.n, self.frames = ws, stats, 0, 0
        self.header = None
        self.got = asyncio.Condition()
        self.last_input = 0
        self.bye = False
        self.reader = asyncio.create_task(self._read())

    async def _read(self) -> None:
        import aiohttp

        while True:
            msg = await self.ws.receive()
            if msg.type == aiohttp.WSMsgType.TEXT:
                data = json.loads(msg.data)
                if data.get("type") == "frame":
                    self.header = data
                elif data.get("type") == "bye":
                    self.bye = True
            elif msg.type == aiohttp.WSMsgType.BINARY and self.header is not None:
                h = self.header
                self.frames += 1
                self.stats["tab_frames"] += 1
                try:
                    await self.ws.send_json({"type": "ack", "seq": h["seq"], "decode_ms": 1})
                except ConnectionError:
                    return
                async with self.got:
                    self.last_input = max(self.last_input, h["input"]) if h["format"] == "png" else self.last_input
                    self.got.notify_all()
            elif msg.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED, aiohttp.WSMsgType.ERROR):
                return

    async def send(self, **msg) -> int:
        self.n += 1
        await self.ws.send_json({**msg, "n": self.n})
        return self.n

    async def exact_frame(self, n: int, timeout: float = 60.0) -> None:
        async with self.got:
            await asyncio.wait_for(self.got.wait_for(lambda: self.last_input >= n), timeout)


async def connect(session, url: str, token: str):
    return await session.ws_connect(url.replace("http://", "ws://") + "/ws?token=" + token, origin=url,
                                    heartbeat=None, max_msg_size=0)


async def visit(session, urls, plan, stats: dict, stop: float) -> None:
    scene, actions, leave = plan
    url, token = urls[scene % len(urls)]
    ws = await connect(session, url, token)
    stats["tabs_opened"] += 1
    tab = Tab(ws, stats)
    try:
        await tab.exact_frame(0)
        for what, arg in actions:
            if time.monotonic() > stop:
                break
            if what == "keys":
                for key in arg:
                    if time.monotonic() < stop:
                        await tab.exact_frame(await tab.send(type="key", key=key))
            elif what == "sets":
                for line in arg:
                    if time.monotonic() < stop:
                        await tab.exact_frame(await tab.send(type="set", set=line))
            elif what in ("orbit", "probe", "zoom"):
                end, k = time.monotonic() + arg, 0
                while time.monotonic() < end:
                    k += 1
                    x = 0.02 * ((k % 40) - 20) / 20
                    if what == "orbit":
                        await tab.send(type="drag", mode="orbit", **{"from": [0, 0], "to": [0.02, x]})
                    elif what == "probe":
                        await tab.send(type="probe", at=[x * 20, x * 10])
                    else:
                        await tab.send(type="zoom", notches=0.5 if k % 2 else -0.5, at=[x, 0.0])
                    await asyncio.sleep(1 / 60)
            elif what == "flood":
                kinds = [{"type": "key", "key": "G"}, {"type": "drag", "mode": "orbit", "from": [0, 0], "to": [0.02, 0.01]},
                         {"type": "zoom", "notches": 0.05, "at": [0.1, 0.0]}, {"type": "ack", "seq": 999999, "decode_ms": 1},
                         {"type": "bogus"}]
                end, k = time.monotonic() + arg, 0
                while time.monotonic() < end:
                    k += 1
                    await asyncio.wait_for(ws.send_str(json.dumps({**kinds[k % len(kinds)], "n": tab.n + k})), 5)
                    if k % 50 == 0:
                        await asyncio.sleep(0)
    except (TimeoutError, ConnectionError, asyncio.TimeoutError):
        stats["tab_errors"] += 1
    finally:
        if leave == "quit" and not ws.closed:
            try:
                await tab.send(type="key", key="Q")
                await asyncio.wait_for(tab.reader, 10)
            except (TimeoutError, ConnectionError, asyncio.TimeoutError):
                stats["tab_errors"] += 1
        elif leave == "abort" and ws._conn is not None and ws._conn.transport is not None:
            ws._conn.transport.abort()  # the socket dropped: no closing handshake, as a killed browser leaves
        await asyncio.wait_for(ws.close(), 10)
        tab.reader.cancel()


async def churn(session, urls, first: int, stats: dict, stop: float) -> None:
    k = first
    while time.monotonic() < stop:
        await visit(session, urls, KEYS_CYCLE[k % len(KEYS_CYCLE)], stats, stop)
        k += CHURN_TABS
        await asyncio.sleep(0.2)


async def probe_tab(session, url, token, times: list, stop: float) -> None:
    """The whole run on the first scene: G and P in turn, each timed to its exact frame (and its render_ms)."""
    ws = await connect(session, url, token)
    tab = Tab(ws, {"tab_frames": 0})
    await tab.exact_frame(0)
    i = 0
    while time.monotonic() < stop:
        t0 = time.perf_counter()
        n = await tab.send(type="key", key="GP"[i % 2])
        await tab.exact_frame(n)
        times.append((time.monotonic(), (time.perf_counter() - t0) * 1e3, tab.header["render_ms"]))
        i += 1
        await asyncio.sleep(0.5)
    await ws.close()
    tab.reader.cancel()


async def feed(server: ServerThread, i: int, stats: dict) -> None:
    scene = await asyncio.get_running_loop().run_in_executor(None, fed_scene, i)
    renderer = server.render.renderer
    await asyncio.wrap_future(server.render._pool.submit(renderer.render_image, scene))
    stats["meshes_fed"] += 1


async def feeder(server: ServerThread, first: int, meshes: int, seconds: float, stats: dict, start: float,
                 stop: float) -> None:
    """Meshes ``first`` to ``meshes``, spread evenly over the run (as fast as the render thread takes them,
    where it cannot keep up)."""
    for i in range(first, meshes):
        due = start + seconds * (i - first) / max(1, meshes - first)
        if due > stop:
            break
        await asyncio.sleep(max(0.0, due - time.monotonic()))
        await feed(server, i, stats)


def process_figures() -> dict:
    status = Path("/proc/self/status").read_text()
    field = {line.split(":")[0]: line.split(":")[1].split() for line in status.splitlines() if ":" in line}
    return {"rss_mb": int(field["VmRSS"][0]) / 1024, "fds": len(os.listdir("/proc/self/fd")),
            "threads": int(field["Threads"][0])}


def moderngl_alive() -> int:
    """moderngl objects Python still holds unreleased: a second count beside the GL's."""
    import moderngl

    kinds = (moderngl.Buffer, moderngl.Texture, moderngl.Program, moderngl.Framebuffer, moderngl.Renderbuffer,
             moderngl.VertexArray, moderngl.TextureCube, moderngl.TextureArray)
    return sum(1 for o in gc.get_objects() if isinstance(o, kinds) and not isinstance(o.mglo, moderngl.InvalidObject))


async def sampler(server: ServerThread, stats: dict, times: list, samples: list, seconds: float,
                  sample_s: float, start: float, on_sample) -> None:
    loop = asyncio.get_running_loop()
    k = 0
    while True:
        k += 1
        due = start + k * sample_s
        if due > start + seconds + 0.5:
            return
        await asyncio.sleep(max(0.0, due - time.monotonic()))
        now = time.monotonic()
        row = {"sample": k, "t": round(now - start, 1), **process_figures()}
        row.update(await loop.run_in_executor(None, server.census))
        row["moderngl_alive"] = await loop.run_in_executor(None, moderngl_alive)
        recent = [(lat, rend) for t, lat, rend in times if t > now - sample_s]
        row["probe_frames"] = len(recent)
        row["probe_p95_ms"] = float(np.percentile([r[0] for r in recent], 95)) if recent else None
        row["probe_render_p95_ms"] = float(np.percentile([r[1] for r in recent], 95)) if recent else None
        row["log_lines"], row["tracebacks"] = server.log.lines, server.log.tracebacks
        before = samples[-1]["log_lines"] if samples else 0
        row["log_lines_per_s"] = round((row["log_lines"] - before) / sample_s, 3)
        row.update({k2: stats[k2] for k2 in ("tab_frames", "tabs_opened", "meshes_fed")})
        samples.append(row)
        on_sample(row)


def soak(seconds: float = MINUTES * 60, sample_s: float = SAMPLE_S, meshes: int = MESHES, size=SIZE,
         small: bool = False, warm_up: float = WARM_UP, on_sample=lambda row: None) -> dict:
    """Keep the servers busy for ``seconds``; a row of figures every ``sample_s``. ``small``: the lighter
    first scene (the suite's short run); ``warm_up``: the share of the run the verdict leaves out."""
    import aiohttp

    server = ServerThread(soak_scenes(small), size)
    stats = {"tab_frames": 0, "tabs_opened": 0, "meshes_fed": 0, "tab_errors": 0}
    samples: list[dict] = []
    times: list = []

    async def main():
        # Before the clock: enough meshes to fill the mesh and texture caches, so that the first samples
        # already see them full, on a machine too loaded to fill them in the warm-up.
        first = min(PRELUDE, meshes)
        for i in range(first):
            await feed(server, i, stats)
        start = time.monotonic()
        stop = start + seconds
        async with aiohttp.ClientSession() as session:
            url, token = server.urls[0]
            work = [probe_tab(session, url, token, times, stop),
                    feeder(server, first, meshes, seconds, stats, start, stop)]
            work += [churn(session, server.urls, k, stats, stop) for k in range(CHURN_TABS)]
            tasks = [asyncio.create_task(w) for w in work]
            await sampler(server, stats, times, samples, seconds, sample_s, start, on_sample)
            _, late = await asyncio.wait(tasks, timeout=3)  # a tab still waiting for a frame is let go
            for task in late:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)

    try:
        asyncio.run(main())
    finally:
        server.stop()
    return {"seconds": seconds, "sample_s": sample_s, "meshes": meshes, "size": list(size), "small": small,
            "warm_up": warm_up, "stats": stats, "log_tail": server.log.tail, "samples": samples,
            "verdict": verdict(samples, warm_up)}


def series_names(samples: list[dict]) -> list[str]:
    return [k for k in samples[0] if k not in NOT_COUNTS]


def verdict(samples: list[dict], warm_up: float = WARM_UP) -> dict:
    """Per series: the maximum over the first third past the warm-up (its plateau), the median over the last
    third (a count that keeps growing moves it; a spike at one sample does not), the bound allowed, and whether
    it held; and the probe's p95 at the end against the start."""
    warm = max(1, round(warm_up * len(samples)))
    rest = samples[warm:]
    if len(rest) < 3:
        return {"ok": False, "why": f"{len(samples)} samples: too few for a warm-up and three thirds"}
    third = max(1, len(rest) // 3)
    out, ok = {}, True
    for name in series_names(samples):
        first = max(r[name] for r in rest[:third])
        last = float(np.median([r[name] for r in rest[-third:]]))
        allowed = first + max(SLACK * first, FLOORS.get(name, COUNT_FLOOR))
        held = last <= allowed
        ok &= held
        out[name] = {"plateau": first, "end": last, "allowed": round(allowed, 2), "levels_off": held}
    # The p95 of one minute's ~95 frames is its 5th slowest frame: the quiet 30-minute run's minutes ranged
    # 36-61 ms while every count stayed flat. So the start and the end are each a third's median, as the
    # counts' end is, not one minute each (which put that run at 1.28x on two single minutes).
    firsts = [r["probe_render_p95_ms"] for r in rest[:third] if r["probe_render_p95_ms"] is not None]
    lasts = [r["probe_render_p95_ms"] for r in rest[-third:] if r["probe_render_p95_ms"] is not None]
    p95 = None
    if firsts and lasts:
        start, end = float(np.median(firsts)), float(np.median(lasts))
        p95 = {"start_ms": start, "end_ms": end, "ratio": end / start, "minutes_ms": [min(firsts + lasts),
                                                                                        max(firsts + lasts)]}
    growth_ok = ok
    p95_ok = p95 is not None and p95["ratio"] <= P95_RATIO
    return {"ok": growth_ok and p95_ok, "counts_level_off": growth_ok, "p95_within": p95_ok, "warm_up_samples": warm,
            "third": third, "series": out, "p95": p95}


# --- the report ------------------------------------------------------------------------------------------

def write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


COLUMNS = (("t", "t (s)", "{:.0f}"), ("rss_mb", "RSS (MB)", "{:.0f}"), ("fds", "fds", "{}"),
           ("threads", "threads", "{}"), ("gl_buffers", "GL buffers", "{}"), ("gl_textures", "GL textures", "{}"),
           ("gl_programs", "GL programs", "{}"), ("gl_framebuffers", "GL FBOs", "{}"),
           ("gl_renderbuffers", "GL RBOs", "{}"), ("gl_vertex_arrays", "GL VAOs", "{}"),
           ("moderngl_alive", "moderngl objects", "{}"), ("cached_meshes", "meshes", "{}"),
           ("cached_textures", "textures", "{}"), ("cached_programs", "programs", "{}"),
           ("render_targets", "targets", "{}"), ("tabs_open", "tabs open", "{}"), ("tabs_opened", "tabs so far", "{}"),
           ("meshes_fed", "meshes fed", "{}"), ("probe_render_p95_ms", "render p95 (ms)", "{:.1f}"),
           ("probe_p95_ms", "key→frame p95 (ms)", "{:.0f}"), ("log_lines_per_s", "log lines/s", "{:.2f}"))


# What the report says of the machine unless --machine says otherwise (kept in the run's JSON).
SHARED_MACHINE = ("2 cores, llvmpipe through EGL, **shared with other work during the run** (other sessions' test "
                  "runs, and this benchmark's own suite test and mutants): the frame times are noisy; the counts are not.")


def report(result: dict, out: Path, command: str) -> str:
    v, samples = result["verdict"], result["samples"]
    lines = ["# `shadeview serve`, soaked", "",
             f"`{command}`: {result['seconds'] / 60:g} minutes, a row every {result['sample_s']:g} s. "
             f"The servers of three scenes on one render thread at {result['size'][0]}x{result['size'][1]}: "
             f"a probe tab pressing G and P in turn, {CHURN_TABS} tabs at a time connecting, orbiting, pressing "
             "keys, sending --set lines, zooming, flooding and leaving (a clean close, Q, a dropped socket), and "
             f"{result['stats']['meshes_fed']:,} scenes of a mesh and textures of their own drawn through the one "
             f"Renderer. {result['stats']['tabs_opened']:,} tabs opened, {result['stats']['tab_frames']:,} frames "
             f"sent to them. The method and the verdict's rule: benchmarks/soak.py's docstring.", "",
             f"**Machine:** {result.get('machine', SHARED_MACHINE)}", "",
             f"**Verdict: {'every series levels off' if v.get('counts_level_off') else 'a series grows'}; "
             + ("frame p95 at the end " + (f"{v['p95']['ratio']:.2f}× the start's ({v['p95']['start_ms']:.1f} → "
                                            f"{v['p95']['end_ms']:.1f} ms render p95, the medians of the first and "
                                            f"last third's minutes, which ranged "
                                            f"{v['p95']['minutes_ms'][0]:.1f}–{v['p95']['minutes_ms'][1]:.1f} ms), "
                                            f"{'within' if v['p95_within'] else 'past'} {P95_RATIO}×"
                                            if v.get("p95") else "not measured")) + ".**", ""]
    if "series" in v:
        grown = [k for k, s in v["series"].items() if not s["levels_off"]]
        lines += [f"Past the warm-up ({v['warm_up_samples']} samples), each series' median over the last "
                  f"{v['third']} samples against its maximum over the first {v['third']} (its plateau), allowed "
                  f"{SLACK:.0%} more "
                  f"(at least {COUNT_FLOOR} for a count, {FLOORS['gl_buffers']} for buffers and vertex arrays, "
                  f"{FLOORS['rss_mb']:g} MB of RSS, {FLOORS['fds']} descriptors): "
                  + ("none grew." if not grown else "grew: " + ", ".join(grown) + "."), "",
                  "| series | plateau (first third's maximum) | end (last third's median) | allowed | levels off |",
                  "|---|---:|---:|---:|---|"]
        for name, s in v["series"].items():
            lines.append(f"| {name} | {s['plateau']:g} | {s['end']:g} | {s['allowed']:g} | "
                         f"{'yes' if s['levels_off'] else '**no**'} |")
        lines.append("")
    lines += ["## Every sample", "", "| " + " | ".join(c[1] for c in COLUMNS) + " |",
              "|" + "---:|" * len(COLUMNS)]
    for r in samples:
        lines.append("| " + " | ".join("–" if r.get(k) is None else f.format(r[k]) for k, _, f in COLUMNS) + " |")
    lines += ["", f"GL objects: counted by the GL (glIs* over every name it handed out); shaders: "
              f"{samples[-1]['gl_shaders'] if samples else '–'} at the end (two a program: moderngl keeps them "
              "attached until the program is released). "
              "moderngl objects: those Python holds unreleased. Caches: the Renderer's mesh, texture and program "
              "caches and its render targets (limits: README, \"Limits\"). Render p95: the probe tab's exact "
              "frames' render_ms over the sample; key→frame: from its key to that frame on the socket. Log lines: "
              f"{samples[-1]['log_lines'] if samples else 0:,} in all, {samples[-1]['tracebacks'] if samples else 0} "
              "tracebacks.", "", "![the soak's series](soak.png)"]
    return "\n".join(lines) + "\n"


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    samples = result["samples"]
    t = [r["t"] / 60 for r in samples]
    fig, axes = plt.subplots(2, 3, figsize=(15, 8), sharex=True)
    panels = [("process", [("rss_mb", "RSS (MB)")]), ("descriptors and threads", [("fds", "fds"), ("threads", "threads")]),
              ("GL objects (the GL's count)", [(k, k[3:]) for k in ("gl_buffers", "gl_textures", "gl_programs",
                                                                    "gl_framebuffers", "gl_renderbuffers",
                                                                    "gl_vertex_arrays")]
               + [("moderngl_alive", "moderngl objects")]),
              ("the Renderer's caches", [(k, k) for k in ("cached_meshes", "cached_textures", "cached_programs",
                                                          "render_targets", "mesh_vertex_arrays", "term_pictures")]),
              ("tabs", [("tabs_open", "open"), ("log_lines_per_s", "log lines/s")]),
              ("probe tab's frame p95 (ms)", [("probe_render_p95_ms", "render"), ("probe_p95_ms", "key → frame")])]
    warm = result["verdict"].get("warm_up_samples", 0)
    for ax, (title, keys) in zip(axes.flat, panels):
        for k, label in keys:
            ax.plot(t, [np.nan if r.get(k) is None else r[k] for r in samples], marker=".", label=label)
        if warm and len(t) > warm:
            ax.axvspan(0, t[warm - 1], color="0.9", zorder=0)
        ax.set_title(title)
        ax.legend(fontsize=7)
        ax.set_ylim(bottom=0)
    for ax in axes[1]:
        ax.set_xlabel("minutes")
    fig.suptitle(f"shadeview serve soaked for {result['seconds'] / 60:g} min (grey: warm-up)")
    fig.tight_layout()
    tmp = path.with_name(path.name + ".tmp.png")
    fig.savefig(tmp, dpi=80)
    os.replace(tmp, path)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=MINUTES)
    ap.add_argument("--sample-s", type=float, default=SAMPLE_S)
    ap.add_argument("--meshes", type=int, default=MESHES)
    ap.add_argument("--size", default=f"{SIZE[0]}x{SIZE[1]}", help="the tabs' frame size, WxH")
    ap.add_argument("--small", action="store_true", help="a light first scene (Suzanne, not the bunny): the suite's run")
    ap.add_argument("--warm-up", type=float, default=WARM_UP, help="the share of the run the verdict leaves out")
    ap.add_argument("-o", "--out", type=Path, default=HERE)
    ap.add_argument("--report", type=Path, metavar="SOAK.JSON",
                    help="no run: write the .md and .png again from a run's JSON (its verdict recomputed)")
    ap.add_argument("--machine", help="what the report says of the machine the run had (default: shared, noisy)")
    args = ap.parse_args()
    if args.report is not None:
        result = json.loads(args.report.read_text())
        if args.machine:
            result["machine"] = args.machine
        args.out.mkdir(parents=True, exist_ok=True)
        result["verdict"] = verdict(result["samples"], result.get("warm_up", WARM_UP))
        command = result.get("command", "python benchmarks/soak.py")
        write_atomic(args.out / "soak.json", (json.dumps(result, indent=1) + "\n").encode())
        write_atomic(args.out / "soak.md", report(result, args.out, command).encode())
        plot(result, args.out / "soak.png")
        return 0 if result["verdict"]["ok"] else 1
    if args.minutes <= 0 or args.sample_s <= 0 or args.meshes < 0 or not 0 <= args.warm_up < 1:
        ap.error("--minutes and --sample-s must be positive, --meshes at least 0, --warm-up in [0, 1)")
    try:
        size = tuple(int(v) for v in args.size.lower().split("x"))
        assert len(size) == 2 and min(size) >= 16
    except (ValueError, AssertionError):
        ap.error(f"--size: expected WxH of at least 16 pixels a side, got {args.size!r}")
    command = "python benchmarks/soak.py" + "".join(
        f" {flag} {value}" for flag, value, default in (("--minutes", f"{args.minutes:g}", f"{MINUTES:g}"),
                                                        ("--sample-s", f"{args.sample_s:g}", f"{SAMPLE_S:g}"),
                                                        ("--meshes", str(args.meshes), str(MESHES)),
                                                        ("--size", args.size, f"{SIZE[0]}x{SIZE[1]}"),
                                                        ("--warm-up", f"{args.warm_up:g}", f"{WARM_UP:g}"))
        if value != default) + (" --small" if args.small else "")

    def say(row):
        print(f"soak: {row['t']:6.0f} s  RSS {row['rss_mb']:.0f} MB  fds {row['fds']}  GL buffers "
              f"{row['gl_buffers']} textures {row['gl_textures']} programs {row['gl_programs']}  meshes fed "
              f"{row['meshes_fed']}  tabs {row['tabs_opened']}  p95 {row['probe_render_p95_ms']}", file=sys.stderr,
              flush=True)

    result = soak(args.minutes * 60, args.sample_s, args.meshes, size, args.small, args.warm_up, on_sample=say)
    result["command"] = command
    if args.machine:
        result["machine"] = args.machine
    args.out.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out / "soak.json", (json.dumps(result, indent=1) + "\n").encode())
    write_atomic(args.out / "soak.md", report(result, args.out, command).encode())
    plot(result, args.out / "soak.png")
    print((args.out / "soak.md").read_text())
    return 0 if result["verdict"]["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
