"""Clean exits (issue 31, item 3): every front end, started as a real process and stopped as a user stops it,
leaves nothing on stderr but its own one-line messages, and exits with its documented status
(docs/reference/cli.md, "Exit status"): 0 for a normal end and for `serve` stopped by either signal, 130 after
Ctrl-C (SIGINT), 143 after SIGTERM.

Each process is waited for until it is ready (serve has printed its URL and a tab is taking frames; batch has
finished jobs; the window is on the X server and being dragged; the notebook's view has printed its URL), then
stopped. The viewer runs in a real window on Xvfb, driven by xdotool, as in test_viewer_window.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from PIL import Image

from conftest import ROOT
from test_viewer_window import _xdotool, display  # noqa: F401  (the fixture)

CUBE = str(ROOT / "meshes" / "cube.obj")
NO_DISPLAY = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
EXIT = {None: 0, signal.SIGINT: 130, signal.SIGTERM: 143}
SAID = {signal.SIGINT: "shadeview: interrupted", signal.SIGTERM: "shadeview: terminated"}



def _default_sigint():
    # A shell runs a background job with SIGINT ignored, and Python then keeps it ignored (no
    # KeyboardInterrupt), as a user's `shadeview serve &` should: a run of the suite in the background
    # would pass that on. Each front end here is a foreground command, stopped as a user's Ctrl-C stops it.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _popen(*args, **kwargs):
    return subprocess.Popen(*args, preexec_fn=_default_sigint, **kwargs)


def quiet(err: str) -> None:
    """Nothing of Python's own on stderr: no traceback, no exception ignored in a callback or a finaliser, no
    thread that died."""
    for word in ("Traceback", "Exception ignored", "Exception in thread", "Error", "Warning"):
        assert word not in err, err[-3000:]


def _finish(proc: subprocess.Popen, timeout: float = 30) -> tuple[str, str]:
    try:
        return proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


# --- serve: a tab taking frames while the server is stopped ------------------------------------------------------

TAB = textwrap.dedent("""
    import asyncio, json, sys
    import aiohttp

    async def main(url):
        ws_url = url.replace("http://", "ws://", 1).replace("/?token=", "/ws?token=", 1)
        async with aiohttp.ClientSession() as s, s.ws_connect(ws_url) as ws:
            frames, x = 0, 0.0
            while True:
                msg = await ws.receive(timeout=30)
                if msg.type == aiohttp.WSMsgType.TEXT:
                    header = json.loads(msg.data)
                    if header.get("type") != "frame":
                        continue
                    data = await ws.receive(timeout=30)
                    if data.type != aiohttp.WSMsgType.BINARY:
                        break
                    frames += 1
                    if frames == 2:
                        print("ready", flush=True)
                    await ws.send_json({"type": "ack", "seq": header["seq"], "decode_ms": 1.0})
                    x = -x + 0.1  # an orbit back and forth: every ack brings another frame
                    await ws.send_json({"type": "drag", "mode": "orbit", "from": [0, 0], "to": [x, 0], "n": frames})
                elif msg.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSING, aiohttp.WSMsgType.CLOSED):
                    break
                elif msg.type == aiohttp.WSMsgType.ERROR:
                    break
            print(json.dumps({"frames": frames, "close": ws.close_code}), flush=True)

    asyncio.run(main(sys.argv[1]))
""")


def _serve(tmp_path, *extra):
    proc = _popen([sys.executable, "-m", "shadeview", "serve", CUBE, "--port", "0", "--size", "64x48",
                             *extra], cwd=tmp_path, env=NO_DISPLAY, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    url = proc.stdout.readline().strip()
    assert url.startswith("http://"), (url, proc.poll())
    return proc, url


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["sigint", "sigterm"])
def test_serve_stopped_with_a_tab_taking_frames_says_stopped_and_nothing_else(tmp_path, sig):
    (tmp_path / "tab.py").write_text(TAB)
    proc, url = _serve(tmp_path)
    tab = _popen([sys.executable, "tab.py", url], cwd=tmp_path, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    try:
        assert tab.stdout.readline().strip() == "ready", tab.stderr.read() if tab.poll() is not None else ""
        proc.send_signal(sig)
        out, err = _finish(proc)
        tab_out, tab_err = _finish(tab)
    finally:
        for p in (proc, tab):
            if p.poll() is None:
                p.kill()
                p.wait()
    assert proc.returncode == 0, err
    quiet(err)
    lines = err.strip().splitlines()
    assert lines[-1] == "shadeview serve: stopped", err
    assert any(" closed after " in line for line in lines), err  # the tab's end, in the server's words
    end = json.loads(tab_out.strip().splitlines()[-1])
    # 1001 "going away", or 1006 where the client's reply found the socket closed: aiohttp's server closes its
    # end as soon as its close frame is out while the tab's handler is reading. Either way, not the timeout.
    assert end["frames"] >= 2 and end["close"] in (1001, 1006), (end, tab_err, err)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["sigint", "sigterm"])
def test_serve_stopped_while_it_starts_is_one_line_or_none(tmp_path, sig):
    """A signal while the GL context is made (after main has begun, before the URL): SIGINT is "interrupted"
    with 130, SIGTERM "terminated" with 143; never a traceback from the render thread it leaves."""
    code = ("import sys, time, shadeview.web.server as s\n"
            "opened = s.RenderThread._open\n"
            "def slow(self, backend):\n"
            "    print('opening', file=sys.stderr, flush=True)\n"
            "    time.sleep(1.0)\n"
            "    opened(self, backend)\n"
            "s.RenderThread._open = slow\n"
            "from shadeview.cli import main\n"
            "sys.exit(main(sys.argv[1:]))\n")
    proc = _popen([sys.executable, "-c", code, "serve", CUBE, "--port", "0", "--size", "64x48"],
                            cwd=tmp_path, env=NO_DISPLAY, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stderr.readline().strip() == "opening"
    proc.send_signal(sig)
    out, err = _finish(proc)
    assert proc.returncode == EXIT[sig], err
    quiet(err)
    assert err.strip() == SAID[sig] and out == "", (out, err)


# --- batch: jobs in flight when it is stopped -------------------------------------------------------------------

def _manifest(folder, views: int):
    (folder / "scene.toml").write_text(f'[mesh]\npath = "{ROOT / "meshes" / "torus-48x24.obj"}"\n'
                                       "[render]\nwidth = 48\nheight = 36\n")
    (folder / "batch.toml").write_text('scene = "scene.toml"\nout = "renders/"\noutputs = ["color", "depth"]\n'
                                       f'[sweep]\nshading = ["flat", "phong"]\norbit = {{ count = {views} }}\n')
    return folder / "batch.toml"


def _whole_output(out) -> int:
    """Every job recorded done has each file it names, whole (a PNG decodes to its last row, an NPY loads with
    its shape); no temporary file is left anywhere. Returns the count of jobs recorded done."""
    import numpy as np

    assert not [p for p in out.rglob("*") if p.name.endswith(".part") or p.name.startswith("run-")], \
        sorted(map(str, out.rglob("*")))
    done = 0
    for record in (out / ".batch").glob("[0-9]*.json"):
        if record.name.endswith(".failed.json"):
            continue
        files = json.loads(record.read_text())["files"]
        for name in files.values():
            path = out / name
            if path.suffix == ".png":
                with Image.open(path) as im:
                    im.load()  # a cut file fails here
                    assert im.size == (48, 36)
            elif path.suffix == ".npy":
                assert np.load(path).shape[:2] == (36, 48)
        done += 1
    return done


@pytest.mark.parametrize("sig", [None, signal.SIGINT, signal.SIGTERM], ids=["done", "sigint", "sigterm"])
def test_batch_ends_whole_after_its_last_job_ctrl_c_or_sigterm(tmp_path, sig):
    m = _manifest(tmp_path, views=2 if sig is None else 20)
    proc = _popen([sys.executable, "-m", "shadeview", "batch", str(m), "--workers", "2"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    state = tmp_path / "renders" / ".batch"
    try:
        if sig is not None:
            deadline = time.time() + 120
            while time.time() < deadline and len(list(state.glob("0*.json"))) < 3 and proc.poll() is None:
                time.sleep(0.02)
            proc.send_signal(sig)  # the batch alone: a terminal's Ctrl-C reaches its workers too, which ignore it
        out, err = _finish(proc, timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == EXIT[sig], err
    quiet(err)
    done = _whole_output(tmp_path / "renders")
    if sig is None:
        assert done == 4 and (tmp_path / "renders" / "index.jsonl").is_file()
        assert err.strip().splitlines()[-1].startswith("batch: all 4 jobs done"), err
    else:
        assert 0 < done < 40, done
        assert err.strip().splitlines()[-1] == SAID[sig], err
        # the run resumes where it stopped, and ends whole
        r = subprocess.run([sys.executable, "-m", "shadeview", "batch", str(m), "--workers", "2"], cwd=tmp_path,
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0 and f"{done} already done" in r.stderr, r.stderr
        assert _whole_output(tmp_path / "renders") == 40


# --- view: a real window on Xvfb ---------------------------------------------------------------------------------

def _window(x_display, tmp_path):
    env = {**os.environ, "DISPLAY": x_display}
    viewer = _popen([sys.executable, "-m", "shadeview", "view", str(ROOT / "meshes" / "icosphere-3.obj"),
                               "--size", "240x180"], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    found = _xdotool(x_display, "search", "--sync", "--onlyvisible", "--name", "shadeview")
    if found.returncode != 0:
        viewer.kill()
        raise AssertionError(found.stderr)
    return viewer, found.stdout.split()[0]


@pytest.mark.parametrize("sig", [None, signal.SIGINT, signal.SIGTERM], ids=["q", "sigint", "sigterm"])
def test_view_quits_on_q_ctrl_c_and_sigterm_in_one_line(display, tmp_path, sig):  # noqa: F811
    viewer, window = _window(display, tmp_path)
    try:
        if sig is None:
            _xdotool(display, "key", "--window", window, "q")
        else:
            # A drag in progress: the window's callbacks run Python code, where a signal's exception raised inside
            # one would be "Exception ignored on calling ctypes callback function" and the window would go on.
            _xdotool(display, "mousemove", "--window", window, "120", "90", "mousedown", "1")
            drag = subprocess.Popen(["sh", "-c", "for i in $(seq 400); do xdotool mousemove --window "
                                     f"{window} $((60 + i % 120)) 90; done"], env={**os.environ, "DISPLAY": display},
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            time.sleep(1.0)
            viewer.send_signal(sig)
        out, err = _finish(viewer, timeout=20)
    finally:
        if sig is not None:
            drag.kill()
            drag.wait()
        if viewer.poll() is None:
            viewer.kill()
            viewer.wait()
    assert viewer.returncode == EXIT[sig], err
    quiet(err)
    assert err.strip() == ("" if sig is None else SAID[sig]), err


# A key's callback that signals the viewer and then runs on: the handler runs inside GLFW's callback, called
# through ctypes, where a raised KeyboardInterrupt would be "Exception ignored on calling ctypes callback
# function" and the window would go on.
IN_A_CALLBACK = textwrap.dedent("""
    import os, signal, sys
    from shadeview.viewer.app import Viewer

    pressed = Viewer.on_key

    def on_key(self, name):
        os.kill(os.getpid(), signal.SIG%s)
        sum(range(100_000))  # Python code after the signal, still inside the callback
        pressed(self, name)

    Viewer.on_key = on_key
    from shadeview.cli import main
    sys.exit(main(sys.argv[1:]))
""")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["sigint", "sigterm"])
def test_view_signalled_inside_a_glfw_callback_quits_in_one_line(display, tmp_path, sig):  # noqa: F811
    env = {**os.environ, "DISPLAY": display}
    code = IN_A_CALLBACK % signal.Signals(sig).name[3:]
    viewer = _popen([sys.executable, "-c", code, "view", CUBE, "--size", "160x120"], cwd=tmp_path, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        found = _xdotool(display, "search", "--sync", "--onlyvisible", "--name", "shadeview")
        assert found.returncode == 0, found.stderr
        _xdotool(display, "key", "--window", found.stdout.split()[0], "g")
        out, err = _finish(viewer, timeout=10)
    finally:
        if viewer.poll() is None:
            viewer.kill()
            viewer.wait()
    assert viewer.returncode == EXIT[sig], err
    quiet(err)
    assert err.strip() == SAID[sig], err


# --- notebook.view: a script that leaves its view running --------------------------------------------------------

SCRIPT = textwrap.dedent("""
    import sys, time
    from shadeview import notebook

    v = notebook.view("slide:spot", size=(48, 32))
    print(v.url, flush=True)
    if sys.argv[1] == "wait":
        try:
            time.sleep(60)
        except KeyboardInterrupt:  # the script's own Ctrl-C; the server's thread must add nothing
            sys.exit(130)
""")


@pytest.mark.parametrize("how", ["exit", "sigint"])
def test_a_script_leaving_a_notebook_view_running_exits_without_a_word(tmp_path, how):
    (tmp_path / "script.py").write_text(SCRIPT)
    (tmp_path / "tab.py").write_text(TAB)
    proc = _popen([sys.executable, "script.py", "wait" if how == "sigint" else "exit"], cwd=tmp_path,
                            env=NO_DISPLAY, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        url = proc.stdout.readline().strip()
        assert url.startswith("http://"), proc.stderr.read() if proc.poll() is not None else url
        if how == "sigint":
            tab = _popen([sys.executable, "tab.py", url], cwd=tmp_path, stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, text=True)
            assert tab.stdout.readline().strip() == "ready"
            proc.send_signal(signal.SIGINT)
        out, err = _finish(proc)
        if how == "sigint":
            tab_out, _ = _finish(tab)
            assert json.loads(tab_out.strip().splitlines()[-1])["close"] in (1001, 1006)  # as for serve
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == (130 if how == "sigint" else 0), err
    quiet(err)
    assert err == "", err
