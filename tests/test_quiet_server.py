"""`shadeview serve` under exhaustion (issue 31, items 1 and 2), with a real server process and raw sockets on
127.0.0.1: silent, trickling and never-acknowledging connections are closed after their stated timeouts; running
out of descriptors is one line per 2 s, never a traceback, and the server serves again once they free; whatever a
client sends is logged escaped and cut, so no line can be forged. The timeouts are shortened for the test by
setting the module's constants before ``main`` runs (the same code, quicker)."""

from __future__ import annotations

import asyncio
import json
import os
import re
import resource
import socket
import subprocess
import sys
import time

import pytest

from conftest import ROOT
from test_serve_guards import Served as GuardedServer

CUBE = str(ROOT / "meshes" / "cube.obj")
NO_DISPLAY = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}


class Served(GuardedServer):
    """test_serve_guards' server process, with its module constants set and a descriptor limit."""

    def __init__(self, cwd, descriptors: int | None = None, **constants):
        sets = "; ".join(f"s.{k} = {v!r}" for k, v in constants.items()) or "pass"
        code = (f"import sys, shadeview.web.server as s; {sets}; from shadeview.cli import main; "
                "sys.exit(main(sys.argv[1:]))")
        limit = (lambda: resource.setrlimit(resource.RLIMIT_NOFILE, (descriptors, descriptors))) if descriptors else None
        self.log_path = cwd / "serve.log"
        with open(self.log_path, "w") as log:
            self.proc = subprocess.Popen([sys.executable, "-c", code, "serve", CUBE, "--port", "0", "--size", "64x48"],
                                         cwd=cwd, env=NO_DISPLAY, stdout=subprocess.PIPE, stderr=log, text=True,
                                         preexec_fn=limit)
        self.url = self.proc.stdout.readline().strip()
        assert self.url.startswith("http://"), (self.url, self.log())
        self.port = int(self.url.split("/?")[0].rsplit(":", 1)[1])
        self.token = self.url.split("token=")[1]

    def log(self) -> str:
        return self.log_path.read_text(encoding="utf-8", errors="backslashreplace")



def page_status(port: int, token: str, timeout: float = 10) -> int:
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as sock:
        sock.sendall(f"GET /?token={token} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n".encode())
        return int(sock.recv(64).split(b" ", 2)[1])


def closed_by_server(sock: socket.socket, within: float) -> bool:
    """Whether the server closes ``sock`` (EOF or reset) within ``within`` seconds."""
    sock.settimeout(within)
    try:
        while sock.recv(4096):
            pass
        return True
    except ConnectionResetError:
        return True
    except TimeoutError:
        return False


def test_silent_and_trickling_connections_are_closed_after_the_header_timeout(tmp_path):
    served = Served(tmp_path, HEADER_TIMEOUT_S=2.0)
    try:
        silent = [socket.create_connection(("127.0.0.1", served.port)) for _ in range(20)]
        trickle = socket.create_connection(("127.0.0.1", served.port))
        t0 = time.monotonic()
        cut = False
        for ch in b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: " + b"a" * 200:  # a byte every 0.05 s, never ended
            try:
                trickle.sendall(bytes([ch]))
            except (BrokenPipeError, ConnectionResetError):
                cut = True
                break
            time.sleep(0.05)
        assert cut or closed_by_server(trickle, 3.0), "a trickling request was never closed"
        assert time.monotonic() - t0 < 5
        assert all(closed_by_server(s, 3.0) for s in silent), "silent sockets were still open"
        assert time.monotonic() - t0 < 9
        assert page_status(served.port, served.token) == 200
        for s in silent + [trickle]:
            s.close()
    finally:
        assert served.stop() == 0
    assert "Traceback" not in served.log(), served.log()[:2000]


async def _handshake_then_silence(served, *, ack_first: bool) -> tuple[float, int | None]:
    """A WebSocket that takes its first frame and then never answers (no ack; with ``ack_first`` no pong):
    how long the server took to close it, and the close code."""
    import aiohttp

    async with aiohttp.ClientSession() as s:
        ws = await s.ws_connect(f"ws://127.0.0.1:{served.port}/ws?token={served.token}", autoping=False)
        header = json.loads((await ws.receive(timeout=20)).data)
        await ws.receive(timeout=20)  # the picture
        if ack_first:
            await ws.send_json({"type": "ack", "seq": header["seq"], "decode_ms": 1.0})
        t0 = time.monotonic()
        while True:
            msg = await ws.receive(timeout=15)
            if msg.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED, aiohttp.WSMsgType.CLOSING,
                            aiohttp.WSMsgType.ERROR):
                return time.monotonic() - t0, ws.close_code


def test_a_tab_that_never_acknowledges_or_answers_a_ping_is_closed(tmp_path):
    served = Served(tmp_path, ACK_TIMEOUT_S=1.5, HEARTBEAT_S=2.0, WATCH_S=0.25)
    try:
        took, code = asyncio.run(_handshake_then_silence(served, ack_first=False))
        assert took < 5 and code == 1008, (took, code)
        took, _ = asyncio.run(_handshake_then_silence(served, ack_first=True))  # acks, then answers no ping
        assert took < 6, took
    finally:
        assert served.stop() == 0
    log = served.log()
    assert "not acknowledged in 1.5 s" in log, log
    assert "Traceback" not in log, log[:2000]


def test_out_of_descriptors_is_one_line_per_two_seconds_and_the_server_comes_back(tmp_path):
    served = Served(tmp_path, descriptors=128, HEADER_TIMEOUT_S=3.0)
    try:
        t0 = time.monotonic()
        socks = []
        for _ in range(500):
            s = socket.socket()
            s.setblocking(False)
            try:
                s.connect(("127.0.0.1", served.port))
            except BlockingIOError:
                pass
            socks.append(s)
        time.sleep(5)
        # The idle timeout has closed the silent sockets it took; a normal tab's page is served again.
        assert page_status(served.port, served.token, timeout=20) == 200
        took = time.monotonic() - t0
        for s in socks:
            s.close()
    finally:
        assert served.stop() == 0
    log = served.log()
    assert "Traceback" not in log and "Errno 24" not in log, log[:3000]
    assert "only 128 file descriptors" in log
    lines = [line for line in log.splitlines() if "out of file descriptors" in line]
    assert 1 <= len(lines) <= took / 2 + 2, lines
    assert re.search(r"\d+ accept\(s\) failed since the last line \(\d+ in all[;)]", lines[0]), lines[0]
    # One accept tried a second while none is free, not asyncio's storm of a retry per failed accept (thousands
    # a second, which the count once showed): the count is of seconds, not of the loop's spinning.
    total = max(int(n) for n in re.findall(r"\((\d+) in all", log))
    assert total <= took + 3, (total, took, lines[-1])


def raw(port: int, head: bytes) -> bytes:
    """Send ``head``; the response's first bytes (a 101's socket is closed once they come)."""
    with socket.create_connection(("127.0.0.1", port), timeout=10) as sock:
        sock.sendall(head)
        return sock.recv(65536)


@pytest.fixture
def served(tmp_path):
    s = Served(tmp_path)
    yield s
    s.stop()


def test_what_a_client_sends_is_logged_escaped_and_cut(served):
    forged = "/%0ashadeview%20serve:%20tab%2099%20(10.0.0.9)%20connected%0a"
    paths = [forged, "/%1b[2J%1b]0;pwned%07", "/a%0d%0ab%00c", "/%ed%a0%80lone", "/%e2%80%a8sep", "/" + "x" * 8000,
             "/" + "x" * 10_000, "/" + "%0a" * 2000]
    for path in paths:
        raw(served.port, f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n".encode())
        time.sleep(2.1)  # past the DropLog's window, so each is logged
    raw(served.port, b"GET / HTTP/1.1\r\nHost: evil\x1b[31m.example\r\nConnection: close\r\n\r\n")
    import aiohttp

    def handshake(extra: str) -> None:
        raw(served.port, (f"GET /ws?token={served.token} HTTP/1.1\r\nHost: 127.0.0.1:{served.port}\r\n"
                          "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"
                          f"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n{extra}\r\n").encode("latin-1"))

    # aiohttp's parser refuses C0 controls in a header (one "bad request" line); a C1 control in UTF-8 and a
    # byte that is no UTF-8 (a lone surrogate once decoded) pass it and must be escaped here.
    handshake("User-Agent: agent\xc2\x9b[2J\xff\r\n")
    handshake("Origin: http://evil\xc2\x9b[2J.example\r\n")  # its "[" once made urlsplit raise

    async def tab():
        async with aiohttp.ClientSession() as s:
            async with s.ws_connect(f"ws://127.0.0.1:{served.port}/ws?token={served.token}") as ws:
                await ws.receive(timeout=20)
                await ws.send_str('{"type": "key", "key": "\\u001b[2J\\n tab 98 connected", "n": 1}')
                await asyncio.sleep(0.5)

    asyncio.run(tab())
    time.sleep(0.5)
    data = served.log_path.read_bytes()
    text = data.decode("utf-8")  # no lone surrogate reached the file (it would not encode)
    assert not re.search(rb"[\x00-\x08\x0b-\x1f\x7f]", data), data[:2000]
    assert "\u2028" not in text
    for line in text.splitlines():
        assert not line.startswith("shadeview serve: tab 9"), line
        assert len(line) < 800, line[:300]
    assert "/\\nshadeview serve: tab 99 (10.0.0.9) connected\\n" in text  # shown, on the refusal's own line
    assert "\\x1b[2J\\x1b]0;pwned\\x07" in text and "a\\r\\nb\\x00c" in text and "\\u2028sep" in text
    assert "lone" in text
    assert "(8001 characters)" in text  # a long path, cut and its length said
    assert "LineTooLong" in text  # a 10 kB one is aiohttp's, in one line
    assert "agent\\x9b[2J\\udcff" in text and "evil\\x9b[2J.example" in text
    assert "Invalid header value char" in text  # the ESC in a Host


def test_shown_escapes_every_character_a_terminal_acts_on():
    from shadeview.web.logtext import LOG_VALUE_CHARS, shown

    assert shown("a\r\nb\x1b[2J\x00\x7f\x9b") == "a\\r\\nb\\x1b[2J\\x00\\x7f\\x9b"
    assert shown("\ud800x\udfff") == "\\ud800x\\udfff"
    assert shown("\u2028\u2029\u202e") == "\\u2028\\u2029\\u202e"
    assert shown("C:\\path\\n") == "C:\\\\path\\\\n"  # a literal backslash-n is not an escaped newline
    assert shown("a\\n", None, backslash=False) == "a\\n"
    assert shown("é 日本 ✓") == "é 日本 ✓"
    long = shown("\n" * 10_000)
    assert len(long) <= LOG_VALUE_CHARS + 30 and long.endswith("(10000 characters)")
