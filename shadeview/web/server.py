"""``shadeview serve``: an aiohttp app with one page, one WebSocket per tab and one render thread.

Every request must name this server in its Host (an IP address or a name it was
started with: a DNS-rebinding page's Host is its own) and carry the token the
printed URL holds, or it gets 403 before any handler runs; a WebSocket whose
Origin is not this server's is refused, and one past MAX_SESSIONS is closed with
its reason. aiohttp's own errors are one rate-limited line each.
Messages are parsed by ``protocol``; nothing a page sends reaches a traceback.

Every connection ends (README, "Limits"): one that has not sent a whole request in HEADER_TIMEOUT_S, or sits
idle that long between requests, is closed by aiohttp's keep-alive timer; a tab that leaves a frame
unacknowledged for ACK_TIMEOUT_S (the first one after its handshake included) is closed by its watchdog; an
idle tab is pinged every HEARTBEAT_S and closed when no pong comes back. Running out of file descriptors is
one line per DESCRIPTOR_LOG_S with a count (``Exhaustion``), never asyncio's traceback per failed accept.
Whatever a client sent is logged through ``logtext.shown``: escaped and cut, so no line can be forged.
"""

from __future__ import annotations

import asyncio
import errno
import hmac
import ipaddress
import itertools
import json
import logging
import os
import resource
import secrets
import signal
import socket
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from importlib import resources
from urllib.parse import urlsplit

from aiohttp import WSMsgType, web

from shadeview.core.errors import ShadeviewError
from shadeview.gpu.renderer import Renderer
from shadeview.model.scene import Scene
from shadeview.model.settings import check_size
from shadeview.viewer.bindings import BINDINGS, MOUSE, key_label
from shadeview.viewer.state import ViewerState
from shadeview.web.frames import Composer, Snapshot, encode
from shadeview.web.logtext import shown
from shadeview.web.protocol import MAX_MESSAGE_BYTES, BadMessage, DropLog, RateLimit, parse
from shadeview.web.session import Session

TOKEN_BYTES = 24  # 192 random bits, as Jupyter's tokens
# Tabs served at once (README, "The viewer in a browser"): a session costs 11 to 18 KB and a share of the one
# render thread; past this, a new tab's WebSocket is closed at once with code 1013 and the reason.
MAX_SESSIONS = 32
# A connection's time to send its request line and headers, and its idle time between requests: aiohttp's
# keep-alive timer runs from the connection's start, so a silent or trickling socket is closed after this.
HEADER_TIMEOUT_S = 10.0
ACK_TIMEOUT_S = 20.0  # a frame sent and not acknowledged: the page acks each frame within a decode's time
HEARTBEAT_S = 30.0  # an idle tab is pinged this often; aiohttp closes it when the pong is half this late
WATCH_S = 1.0  # how often a tab's watchdog looks
DESCRIPTOR_LOG_S = 2.0  # at most one "out of file descriptors" line in this time
LOW_DESCRIPTORS = 1024  # a hard limit below this is said at start: each tab and each idle socket holds one
_OUT_OF = (errno.EMFILE, errno.ENFILE, errno.ENOBUFS, errno.ENOMEM)


class RenderThread:
    """The one GL context, on a thread of its own: a context belongs to the thread that made it,
    and rendering must never block the event loop that serves the other tabs."""

    def __init__(self, backend: str = "auto"):
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="shadeview-render")
        self.renderer: Renderer | None = None
        self._pool.submit(self._open, backend).result()  # a missing backend fails here, before any socket opens

    def _open(self, backend: str) -> None:
        self.renderer = Renderer(backend=backend)
        self.renderer.programs.live = True  # the page's sliders set uniforms and compile nothing
        self.composer = Composer(self.renderer)

    @property
    def max_size(self) -> int:
        return self.renderer.max_size

    def frame(self, snap: Snapshot, fmt: str) -> tuple[bytes, float, float]:
        t0 = time.perf_counter()
        image = self.composer.compose(snap)
        t1 = time.perf_counter()
        data = encode(image, fmt)
        return data, (t1 - t0) * 1e3, (time.perf_counter() - t1) * 1e3

    async def render(self, snap: Snapshot, fmt: str):
        return await asyncio.get_running_loop().run_in_executor(self._pool, self.frame, snap, fmt)

    def close(self) -> None:
        def shut():
            self.composer.release()
            self.renderer.close()

        if self.renderer is not None:
            try:
                self._pool.submit(shut).result()
            except RuntimeError:  # the interpreter is exiting and took the pool's thread: the exit frees the context
                pass
            self.renderer = None
        self._pool.shutdown()


def page_config(scene: Scene, size: tuple[int, int]) -> dict:
    """What the page is told when it loads: the binding table for its keys and help, and the frame size."""
    keys = [{"keys": list(b.keys), "label": key_label(b), "help": b.help} for b in BINDINGS]
    mouse = [f"{gesture}: {action}" for gesture, action in MOUSE if not gesture.startswith("drop")]  # no uploads
    return {"bindings": keys, "mouse": " · ".join(mouse),
            "size": list(size), "title": os.path.basename(scene.source)}  # the page needs no server paths


class Server:
    def __init__(self, scene: Scene, *, size: tuple[int, int], shading: str | None, render: RenderThread,
                 token: str | None = None, err=sys.stderr, host: str = "127.0.0.1", frame_ancestors: str = "'none'"):
        self.scene, self.size, self.shading, self.render = scene, check_size(size), shading, render
        render.renderer.check(scene)  # lights no program can hold: refused now, not at a tab's first frame
        # The pages that may show this one in a frame: none for `shadeview serve`; a notebook's, for a notebook's
        # iframe (shadeview.notebook), where the token in the iframe's URL still guards every request.
        self.frame_ancestors = frame_ancestors
        self.token = token or secrets.token_urlsafe(TOKEN_BYTES)
        self.names = host_names(host)
        self.err = err
        self.drops = DropLog(self.log)
        # apart, so bad messages never hide that a flood is going on; a flood's messages are read slower, not dropped
        self.floods = DropLog(self.log, what="reading slower from")
        self.refusals = DropLog(self.log, what="refused a request from")
        self.bad_requests = DropLog(self.log, what="refused a request from")  # aiohttp's own errors
        self.sockets: set[web.WebSocketResponse] = set()
        self._ids = itertools.count(1)
        self._joining = 0  # tabs between the cap's check and their place in self.sockets
        page = resources.files(__package__).joinpath("page.html").read_text(encoding="utf-8")
        # "<" escaped, so no value in the config can end the script element it sits in.
        config = json.dumps(page_config(scene, size)).replace("<", "\\u003c")
        self._page = page.replace("{{CONFIG}}", config)

    def log(self, line: str) -> None:
        # The client's values in ``line`` are escaped where they were put in; this pass over the whole line
        # (backslashes kept) is so that one missed never breaks a line or reaches the terminal.
        print(f"shadeview serve: {shown(line, None, backslash=False)}", file=self.err, flush=True)

    def app(self) -> web.Application:
        app = web.Application(middlewares=[self._need_host, self._need_token], client_max_size=MAX_MESSAGE_BYTES)
        app.router.add_get("/", self.page)
        app.router.add_get("/ws", self.websocket)
        app.on_shutdown.append(self._close_sockets)
        return app

    async def _close_sockets(self, _app) -> None:
        for ws in list(self.sockets):
            await ws.close(code=1001, message=b"the server is stopping")

    # --- requests ---------------------------------------------------------------

    @web.middleware
    async def _need_host(self, request: web.Request, handler):
        """A Host that is an IP address or a name this server was started with: a DNS-rebinding page, whose
        Host is its own name, gets nothing (the port is not checked: a tunnel may give any)."""
        if not host_allowed(request.host, self.names):
            self.refusals.drop(request.remote or "?", f"{request.method} {shown(request.path)} for another Host "
                                                      f"({shown(request.host, 80)})")
            return web.Response(status=403, text="403: this shadeview server answers only to the Host it was "
                                                 "started with, or an IP address\n")
        return await handler(request)

    @web.middleware
    async def _need_token(self, request: web.Request, handler):
        given = request.query.get("token", "")
        if not hmac.compare_digest(given.encode("utf-8", "replace"), self.token.encode()):
            self.refusals.drop(request.remote or "?", f"{request.method} {shown(request.path)} without the right "
                                                      "token")
            return web.Response(status=403, text="403: this shadeview server needs the token from the URL it printed\n")
        return await handler(request)

    async def page(self, request: web.Request) -> web.Response:
        nonce = secrets.token_urlsafe(16)
        csp = (f"default-src 'none'; script-src 'nonce-{nonce}'; style-src 'nonce-{nonce}'; img-src blob:; "
               f"connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors {self.frame_ancestors}")
        return web.Response(text=self._page.replace("{{NONCE}}", nonce), content_type="text/html", headers={
            "Content-Security-Policy": csp, "Referrer-Policy": "no-referrer", "Cache-Control": "no-store",
            "X-Content-Type-Options": "nosniff"})

    async def websocket(self, request: web.Request) -> web.StreamResponse:
        origin = request.headers.get("Origin")
        if origin is not None and not same_origin(origin, request.host):
            self.refusals.drop(request.remote or "?", f"a WebSocket from another origin ({shown(origin, 80)})")
            return web.Response(status=403, text="403: WebSocket from another origin\n")
        # No compression: the frames are PNG and JPEG already. The heartbeat's pings are answered by any
        # browser, idle or not; a half-open socket's are not, and it is closed.
        ws = web.WebSocketResponse(max_msg_size=MAX_MESSAGE_BYTES, compress=False, heartbeat=HEARTBEAT_S)
        full = len(self.sockets) + self._joining >= MAX_SESSIONS  # a place is held across the handshake's await
        self._joining += not full
        try:
            await ws.prepare(request)
        finally:
            self._joining -= not full
        if full:  # closed with its reason, which the page shows
            self.refusals.drop(request.remote or "?", f"a new tab: the limit of {MAX_SESSIONS} sessions is reached")
            await ws.close(code=1013, message=f"the server holds its limit of {MAX_SESSIONS} sessions; "
                                              "close another tab, then reload".encode())
            return ws
        name = f"tab {next(self._ids)} ({request.remote})"
        state = ViewerState.for_scene(self.scene, self.shading)
        state.max_samples = self.render.renderer.max_samples  # U cycles the counts this GL has, from its default
        state.samples = self.render.renderer.samples_for(self.scene)
        session = Session(state, self.size, name, self.render.render, ws.send_json, ws.send_bytes, log=self.log)
        self.sockets.add(ws)
        self.log(f"{name} connected ({shown(request.headers.get('User-Agent', 'no User-Agent'), 120)})")
        pump = asyncio.create_task(self._pump(session, ws))
        watch = asyncio.create_task(self._watch(session, ws))
        limit = RateLimit()
        try:
            async for msg in ws:
                if msg.type not in (WSMsgType.TEXT, WSMsgType.BINARY):
                    continue
                wait = limit.wait()
                if wait > 0.0:
                    # Past the rate, this tab's socket is read no faster than the rate: its messages wait in
                    # the kernel's buffer and its sends block (TCP's back-pressure), so a flood costs this
                    # loop the rate's parsing, not the flood's, and the other tabs are read as before.
                    self.floods.drop(name, f"flood: more than {limit.rate:g} messages a second; its messages are "
                                           f"read at {limit.rate:g} a second, none dropped")
                    await asyncio.sleep(wait)
                try:
                    session.handle(parse(msg.data))
                except BadMessage as exc:
                    self.drops.drop(name, str(exc))
                except (ShadeviewError, ArithmeticError, LookupError, TypeError, ValueError) as exc:
                    # a valid message the state still cannot apply ends neither the tab nor the server
                    self.drops.drop(name, f"{type(exc).__name__} while applying it: {shown(exc)}")
            if ws.exception() is not None:  # e.g. a message over max_msg_size: aiohttp closes with 1009
                self.log(f"{name}: closing its socket: {shown(ws.exception())}")
        finally:
            pump.cancel()
            watch.cancel()
            self.sockets.discard(ws)
            await ws.close()
            self.log(f"{name} closed after {session.frames} frames")
        return ws

    async def _watch(self, session: Session, ws: web.WebSocketResponse) -> None:
        """Close a tab that holds a frame unacknowledged past ACK_TIMEOUT_S: a socket that did the handshake
        and reads nothing, or a page that died with its socket open."""
        while not ws.closed:
            await asyncio.sleep(WATCH_S)
            late = session.unacknowledged_for()
            if late is not None and late > ACK_TIMEOUT_S:
                self.log(f"{session.name}: closing it: frame {session.seq} not acknowledged in {ACK_TIMEOUT_S:g} s")
                await ws.close(code=1008, message=f"no acknowledgement of a frame in {ACK_TIMEOUT_S:g} s".encode())
                return

    async def _pump(self, session: Session, ws: web.WebSocketResponse) -> None:
        try:
            await session.run()
        except (ConnectionError, RuntimeError):  # the tab went away mid-frame
            pass
        except (ShadeviewError, ArithmeticError, LookupError, TypeError, ValueError) as exc:
            # the tab ends, in one line: never a tab that closes after some frames without a word
            self.log(f"{session.name}: its frames stopped: {type(exc).__name__}: {shown(exc)}")
        finally:
            await ws.close()


def host_names(host: str) -> frozenset[str]:
    """The names a request's Host may give: localhost, the --host, and the machine's names where it listens
    beyond loopback."""
    names = {"localhost", host.strip("[]").lower()}
    if not is_loopback(host):
        names |= {socket.gethostname().lower(), socket.getfqdn().lower()}
    return frozenset(names)


def host_allowed(host: str, names: frozenset[str]) -> bool:
    """Whether a Host header (with or without its port) is an IP address or one of ``names``."""
    try:
        name = urlsplit("//" + host).hostname or ""
    except ValueError:
        return False
    try:
        ipaddress.ip_address(name)
        return True
    except ValueError:
        return name.rstrip(".").lower() in names


class OneLineLog(logging.Handler):
    """aiohttp's own error log (a malformed request, an over-long URL or header): one line each, through a
    DropLog, so a stream of bad requests is a few lines, never a traceback apiece."""

    def __init__(self, drops: DropLog):
        super().__init__(logging.INFO)
        self.drops = drops

    def emit(self, record: logging.LogRecord) -> None:
        exc = record.exc_info[1] if record.exc_info else None
        who = str(record.args[0]) if isinstance(record.args, tuple) and record.args else "?"
        text = " ".join(str(getattr(exc, "message", None) or exc or record.getMessage()).split())
        # What the client sent follows the first ": " (its URL or header): left out, so the reason is the same
        # for every such request and the DropLog holds repeats back.
        reason = f"{type(exc).__name__}: {text.split(': ', 1)[0][:100]}" if exc is not None else text[:140]
        self.drops.drop(shown(who, 60), f"a bad request ({shown(reason)})")


def server_logger(drops: DropLog) -> logging.Logger:
    """The logger aiohttp's request handlers write to: one line each (``OneLineLog``), nothing to the root."""
    log = logging.getLogger("shadeview.serve.aiohttp")
    log.propagate = False
    log.setLevel(logging.INFO)
    log.handlers[:] = [OneLineLog(drops)]
    return log


class Exhaustion:
    """asyncio's exception handler for the serving loop. An accept that fails for want of a descriptor (EMFILE,
    ENFILE) or of memory is counted, and said in one line at most every DESCRIPTOR_LOG_S, where asyncio would
    log a traceback for each (tens of thousands a minute: its accept loop retries on every tick). asyncio keeps
    the listening socket and tries again each second, so tabs are served as soon as descriptors free; anything
    else goes to the loop's default handler."""

    def __init__(self, log, clock=time.monotonic):
        self.log, self.clock = log, clock
        self.failed = 0  # accepts that failed since the last line
        self.total = 0
        self._last = -float("inf")
        self._flush: asyncio.TimerHandle | None = None

    def __call__(self, loop: asyncio.AbstractEventLoop, context: dict) -> None:
        exc = context.get("exception")
        if isinstance(exc, ValueError) and "_start_serving" in repr(context.get("handle")):
            # asyncio's accept loop schedules a retry for each failed accept of a burst, not one: those still
            # due when the server stops find its socket closed ("Invalid file descriptor: -1"), which is no fault
            return
        if not (isinstance(exc, OSError) and exc.errno in _OUT_OF):
            loop.default_exception_handler(context)
            return
        self.failed += 1
        self.total += 1
        wait = self._last + DESCRIPTOR_LOG_S - self.clock()
        if wait <= 0:
            self.say()
        elif self._flush is None:  # the count since the last line is said when its time comes, even if all stops
            self._flush = loop.call_later(wait, self.say)

    def say(self) -> None:
        self._flush = None
        if not self.failed:
            return
        soft = resource.getrlimit(resource.RLIMIT_NOFILE)[0]
        self.log(f"out of file descriptors (limit {soft}): {self.failed} accept(s) failed since the last line "
                 f"({self.total} in all; one is tried a second while none is free); new connections wait in the "
                 f"kernel's backlog until idle ones close (after {HEADER_TIMEOUT_S:g} s)")
        self.failed, self._last = 0, self.clock()


class ServingLoop(asyncio.SelectorEventLoop):
    """asyncio's loop, taking one connection a turn. Its accept loop tries ``backlog`` (128) accepts each time the
    listening socket is readable and, for each one that fails for want of a descriptor, pauses the socket and
    schedules a retry of its own: 128 retries, each trying 128 more, a storm of thousands of failed accepts a
    second that ``Exhaustion`` counted (benchmarks/fd_exhaustion.py, before this loop: 6,528 in 2 s, 8% of a core,
    where now it is 2 and 0%). One accept a turn gives one
    failure, one pause and one retry a second; a turn is microseconds, so a burst of tabs is still taken at once."""

    def _accept_connection(self, protocol_factory, sock, sslcontext=None, server=None, backlog=100, *rest):
        super()._accept_connection(protocol_factory, sock, sslcontext, server, 1, *rest)


def raise_descriptor_limit(log) -> int:
    """The soft limit on open files raised to the hard one (each tab and each idle socket holds one); said
    when even that is below LOW_DESCRIPTORS. Returns the limit now in force."""
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if hard == resource.RLIM_INFINITY or hard > soft:
        target = hard if hard != resource.RLIM_INFINITY else max(soft, 65536)
        try:
            resource.setrlimit(resource.RLIMIT_NOFILE, (target, hard))
            soft = target
        except (ValueError, OSError):
            pass
    if soft < LOW_DESCRIPTORS:
        log(f"warning: only {soft} file descriptors (ulimit -n, hard limit {hard}); each tab and each idle "
            "connection holds one, so fewer than that connect at once")
    return soft


async def start(server: Server, host: str, port: int) -> web.AppRunner:
    """The app listening on host:port (0: a free one), with its timeouts and the exhaustion handler: one
    place for `shadeview serve` and a notebook's view."""
    asyncio.get_running_loop().set_exception_handler(Exhaustion(server.log))
    runner = web.AppRunner(server.app(), access_log=None, handle_signals=False, shutdown_timeout=2.0,
                           logger=server_logger(server.bad_requests), keepalive_timeout=HEADER_TIMEOUT_S)
    await runner.setup()
    try:
        await web.TCPSite(runner, host, port).start()
    except BaseException:
        await runner.cleanup()
        raise
    return runner


def same_origin(origin: str, host: str) -> bool:
    try:
        parts = urlsplit(origin)
    except ValueError:  # "http://a[b": not a URL, so no origin of ours
        return False
    return parts.scheme in ("http", "https") and parts.netloc.lower() == host.lower()


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def url_for(host: str, port: int, token: str) -> str:
    if host in ("0.0.0.0", "::", ""):
        host = socket.gethostname()
    if ":" in host:
        host = f"[{host}]"
    return f"http://{host}:{port}/?token={token}"


def serve(scene: Scene, *, host: str = "127.0.0.1", port: int = 8765, size=(960, 540), shading=None,
          backend: str = "auto", out=sys.stdout, err=sys.stderr) -> int:
    size = check_size(size, "--size")  # before the GL and the socket
    raise_descriptor_limit(lambda line: print(f"shadeview serve: {line}", file=err, flush=True))
    render = RenderThread(backend)
    try:
        if max(size) > render.max_size:
            raise ShadeviewError(f"--size {size[0]}x{size[1]} exceeds this GL's maximum of {render.max_size} "
                                 "pixels a side")
        server = Server(scene, size=size, shading=shading, render=render, err=err, host=host)
        with asyncio.Runner(loop_factory=ServingLoop) as runner:
            return runner.run(_run(server, host, port, out))
    finally:
        render.close()


async def _run(server: Server, host: str, port: int, out) -> int:
    try:
        runner = await start(server, host, port)
    except OSError as exc:
        hint = "; --port 0 picks a free port" if port else ""
        raise ShadeviewError(f"cannot listen on {host}:{port}: {exc.strerror or exc}{hint}") from None
    port = runner.addresses[0][1]
    if not is_loopback(host):
        server.log(f"warning: listening on {host}, so anyone who can reach this machine's network can connect; "
                   "only the token in the URL keeps them out")
    else:
        server.log(f"from another machine: ssh -N -L {port}:127.0.0.1:{port} {socket.gethostname()}, "
                   "then open the URL there")
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    for sig in previous:  # before the URL: whoever reads it may stop us at once
        loop.add_signal_handler(sig, stop.set)
    print(url_for(host, port, server.token), file=out, flush=True)
    try:
        await stop.wait()
    finally:
        try:
            await runner.cleanup()  # a second signal while the tabs are closed changes nothing: stop is set
        finally:
            for sig, handler in previous.items():
                loop.remove_signal_handler(sig)  # which puts back Python's default, not what was there
                signal.signal(sig, handler)
    server.log("stopped")
    return 0
