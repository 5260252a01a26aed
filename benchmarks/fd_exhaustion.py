"""`shadeview serve` out of file descriptors (issue 31, item 1's acceptance): does a normal tab still get frames?

Real processes and sockets on 127.0.0.1. A `shadeview serve` of the cube runs under ``ulimit -n 128`` (soft and
hard, so it cannot raise its own); this script opens SILENT TCP connections to it that never send a byte and
keeps every one open to the end. Those past the server's descriptors are not accepted: they wait in the
kernel's backlog (or for their SYN to be answered) until the header timeout (``HEADER_TIMEOUT_S``) has closed
the ones it took. After WAIT seconds, with the silent sockets still open, a normal tab connects through the
page's WebSocket protocol (the token from the printed URL, an ack for each frame, a drag after each ack) and
takes frames for TAB_SECONDS. Every line of the server's log is timestamped as it comes.

    python benchmarks/fd_exhaustion.py [-o benchmarks] [--sockets 500] [--descriptors 128]

writes fd_exhaustion.json and fd_exhaustion.md: the tab's time to its first frame and its frame rate, how many
silent sockets the server closed by then, the log's lines (all of them, the "out of file descriptors" ones, the
most in any 2 s, tracebacks), and the server's exit. Exit status 1 where the acceptance fails: no frame, more
than one descriptor line in some 2 s, or a traceback.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import resource
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
MESH = ROOT / "meshes" / "cube.obj"
SIZE = "64x48"
TAB_SECONDS = 5.0
FIRST_FRAME_TIMEOUT_S = 180.0
WINDOW_S = 2.0  # the log's bound: at most one descriptor line in any window this long
# Lines are timed as this process reads them from the pipe, a few ms after the server wrote them: two lines the
# server wrote 2.000 s apart may be read 1.99 s apart. A window this much shorter is what the bound is held to.
JITTER_S = 0.05


def header_timeout() -> float:
    sys.path.insert(0, str(ROOT))
    from shadeview.web.server import HEADER_TIMEOUT_S  # the checkout's own value

    return HEADER_TIMEOUT_S


class Log:
    """The server's stderr, each line with the monotonic time it arrived."""

    def __init__(self, stream):
        self.lines: list[tuple[float, str]] = []
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream) -> None:
        for line in stream:
            self.lines.append((time.monotonic(), line.rstrip("\n")))

    def join(self) -> None:
        self._thread.join(timeout=10)


def most_in_window(times: list[float], window: float) -> int:
    best, j = 0, 0
    for i, t in enumerate(times):
        while times[j] <= t - window:
            j += 1
        best = max(best, i - j + 1)
    return best


def cpu_seconds(pid: int) -> float:
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def closed_by_server(sock: socket.socket) -> bool:
    """Whether the server has closed ``sock`` (EOF or reset waiting to be read); never blocks."""
    try:
        return sock.recv(1, socket.MSG_PEEK | socket.MSG_DONTWAIT) == b""
    except (BlockingIOError, InterruptedError):
        return False
    except OSError:  # reset, or a connect that never completed and failed
        return True


async def tab(url: str) -> dict:
    import aiohttp

    ws_url = url.replace("http://", "ws://", 1).replace("/?token=", "/ws?token=", 1)
    t0 = time.monotonic()
    timeout = aiohttp.ClientTimeout(total=None, connect=FIRST_FRAME_TIMEOUT_S, sock_connect=FIRST_FRAME_TIMEOUT_S)
    async with aiohttp.ClientSession(timeout=timeout) as s, s.ws_connect(ws_url) as ws:
        connected = time.monotonic() - t0
        first, frames, x = None, 0, 0.0
        end = None
        while end is None or time.monotonic() < end:
            header = await ws.receive_json(timeout=30)
            if header.get("type") != "frame":
                continue
            await ws.receive_bytes(timeout=30)
            frames += 1
            if first is None:
                first = time.monotonic() - t0
                end = time.monotonic() + TAB_SECONDS
            await ws.send_json({"type": "ack", "seq": header["seq"], "decode_ms": 1.0})
            x = -x + 0.1
            await ws.send_json({"type": "drag", "mode": "orbit", "from": [0, 0], "to": [x, 0], "n": frames})
    return {"connected_s": connected, "first_frame_s": first, "frames": frames, "fps": (frames - 1) / TAB_SECONDS}


def run(sockets: int, descriptors: int) -> dict:
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if hard != resource.RLIM_INFINITY and hard < sockets + 64:
        sys.exit(f"fd_exhaustion: this process needs {sockets + 64} descriptors; its hard limit is {hard}")
    resource.setrlimit(resource.RLIMIT_NOFILE, (hard if hard != resource.RLIM_INFINITY else sockets + 1024, hard))
    wait = header_timeout() + 5.0

    def limit():
        resource.setrlimit(resource.RLIMIT_NOFILE, (descriptors, descriptors))

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.Popen([sys.executable, "-m", "shadeview", "serve", str(MESH), "--port", "0", "--size", SIZE],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=limit)
    url = proc.stdout.readline().strip()
    log = Log(proc.stderr)
    if not url.startswith("http://"):
        proc.kill()
        sys.exit(f"fd_exhaustion: the server did not start: {url!r}")
    port = int(url.split("/?")[0].rsplit(":", 1)[1])
    time.sleep(1.0)
    idle_cpu = cpu_seconds(proc.pid)
    time.sleep(2.0)
    idle_cpu = (cpu_seconds(proc.pid) - idle_cpu) / 2.0
    attack = time.monotonic()
    cpu0 = cpu_seconds(proc.pid)
    silent, refused = [], 0
    for _ in range(sockets):
        s = socket.socket()
        s.setblocking(False)
        try:
            s.connect(("127.0.0.1", port))
        except BlockingIOError:
            pass
        except OSError:
            refused += 1
        silent.append(s)
    time.sleep(wait)
    attack_cpu = (cpu_seconds(proc.pid) - cpu0) / (time.monotonic() - attack)
    closed_before_tab = sum(map(closed_by_server, silent))
    tab_start = time.monotonic()
    try:
        result = asyncio.run(tab(url))
    except Exception as exc:  # no frame: said in the report, and the exit status
        result = {"error": f"{type(exc).__name__}: {exc}", "first_frame_s": None, "frames": 0}
    tab_end = time.monotonic()
    closed_after_tab = sum(map(closed_by_server, silent))
    for s in silent:
        s.close()
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    try:
        code = proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        code = proc.wait()
    log.join()
    lines = log.lines
    during = [(t, line) for t, line in lines if attack <= t <= tab_end]
    fd_times = [t for t, line in lines if "out of file descriptors" in line]
    return {
        "sockets": sockets, "descriptors": descriptors, "header_timeout_s": header_timeout(), "wait_s": wait,
        "connects_refused_at_once": refused,
        "silent_closed_by_server_before_tab": closed_before_tab, "silent_closed_by_server_after_tab": closed_after_tab,
        "tab": result, "tab_wall_s": tab_end - tab_start, "attack_s": tab_end - attack,
        "log_lines": len(lines), "log_lines_during_attack": len(during),
        "descriptor_lines": len(fd_times),
        "server_cpu_idle": idle_cpu, "server_cpu_before_tab": attack_cpu,
        "most_descriptor_lines_in_2s": most_in_window(fd_times, WINDOW_S - JITTER_S) if fd_times else 0,
        "most_log_lines_in_2s_during_attack": most_in_window([t for t, _ in during], WINDOW_S) if during else 0,
        "smallest_gap_between_descriptor_lines_s": min((b - a for a, b in zip(fd_times, fd_times[1:])), default=None),
        "tracebacks": sum("Traceback" in line for _, line in lines),
        "errno_24_lines": sum("Errno 24" in line for _, line in lines),
        "exit_code": code,
        "log_sample": [f"{t - attack:7.2f} s  {line}" for t, line in lines[:12]] + (
            ["..."] + [f"{t - attack:7.2f} s  {line}" for t, line in lines[-4:]] if len(lines) > 16 else []),
    }


def verdict(r: dict) -> list[str]:
    failed = []
    if not r["tab"].get("frames"):
        failed.append("the tab got no frame")
    if r["most_descriptor_lines_in_2s"] > 1:
        failed.append(f"{r['most_descriptor_lines_in_2s']} descriptor lines in one 2 s window")
    if r["tracebacks"] or r["errno_24_lines"]:
        failed.append("a traceback or an Errno 24 line in the log")
    if r["exit_code"] != 0:
        failed.append(f"the server exited {r['exit_code']}")
    return failed


def markdown(r: dict, failed: list[str]) -> str:
    t = r["tab"]
    first = f"{t['first_frame_s']:.1f} s" if t.get("first_frame_s") is not None else "never"
    rows = [
        ("silent sockets opened (kept open to the end)", f"{r['sockets']}"),
        ("the server's descriptors (soft = hard)", f"{r['descriptors']}"),
        ("header timeout (HEADER_TIMEOUT_S); the tab connects after", f"{r['header_timeout_s']:g} s; {r['wait_s']:g} s"),
        ("silent sockets the server had closed when the tab connected", f"{r['silent_closed_by_server_before_tab']}"),
        ("... and when the tab was done", f"{r['silent_closed_by_server_after_tab']}"),
        ("the tab's WebSocket open, after", f"{t['connected_s']:.1f} s" if "connected_s" in t else t.get("error", "")),
        ("the tab's first frame, after", first),
        (f"the tab's frames in the {TAB_SECONDS:g} s after its first", f"{t['frames']} ({t.get('fps', 0):.0f} a second)"),
        ("log lines, all / during the attack", f"{r['log_lines']} / {r['log_lines_during_attack']}"),
        ("\"out of file descriptors\" lines", f"{r['descriptor_lines']}"),
        (f"most of them in any 2 s (bound 1; {JITTER_S * 1e3:.0f} ms allowed for reading the pipe)",
         f"{r['most_descriptor_lines_in_2s']}"),
        ("the server's CPU, idle / under the attack before the tab", f"{r['server_cpu_idle']:.0%} / "
         f"{r['server_cpu_before_tab']:.0%} of a core"),
        ("most log lines of any kind in any 2 s of the attack", f"{r['most_log_lines_in_2s_during_attack']}"),
        ("smallest gap between two descriptor lines",
         f"{r['smallest_gap_between_descriptor_lines_s']:.2f} s" if r["smallest_gap_between_descriptor_lines_s"] else "-"),
        ("tracebacks / Errno 24 lines", f"{r['tracebacks']} / {r['errno_24_lines']}"),
        ("the server's exit on SIGINT", f"{r['exit_code']}"),
    ]
    out = ["# `shadeview serve` out of file descriptors", "",
           f"`python benchmarks/fd_exhaustion.py`: the cube at {SIZE} under `ulimit -n {r['descriptors']}`, "
           f"{r['sockets']} silent TCP connections that never send a byte, kept open throughout; after "
           f"{r['wait_s']:g} s a normal tab (the page's WebSocket protocol, token, ack and a drag per frame) "
           "connects beside them. Times from the first silent connection, or from the tab's connect.", "",
           "| | |", "|---|---|"]
    out += [f"| {a} | {b} |" for a, b in rows]
    out += ["", "The tab's connection waits in the kernel's backlog behind the silent ones, which the server takes "
            f"as many at a time as its free descriptors allow ({r['silent_closed_by_server_before_tab']} in the first "
            f"cycle here) and closes {r['header_timeout_s']:g} s later: its wait is anything "
            f"from nothing to about two header timeouts, by where in that cycle it comes. Before the server took one "
            "connection a turn (`ServingLoop`), asyncio's accept retries stormed: 6,528 failed accepts in 2 s and 8% "
            "of a core in this run's place, where now one is tried a second."]
    out += ["", "**Acceptance** (issue 31: a normal tab gets frames; at most one descriptor line per 2 s; no "
            "traceback): " + ("met." if not failed else "NOT met: " + "; ".join(failed)), "",
            "The server's log, each line with its time from the first silent connection:", "", "```"]
    out += r["log_sample"] + ["```", ""]
    return "\n".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", default=str(HERE), help="folder for fd_exhaustion.json and .md")
    ap.add_argument("--sockets", type=int, default=500)
    ap.add_argument("--descriptors", type=int, default=128)
    args = ap.parse_args()
    r = run(args.sockets, args.descriptors)
    failed = verdict(r)
    out = Path(args.output)
    for name, text in (("fd_exhaustion.json", json.dumps(r, indent=2) + "\n"), ("fd_exhaustion.md", markdown(r, failed))):
        tmp = out / (name + ".part")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, out / name)
    print(markdown(r, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
