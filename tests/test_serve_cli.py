"""`shadeview serve` on the command line: its errors, its warning, its one printed line, its stop."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import urllib.request

from conftest import ROOT

CUBE = str(ROOT / "meshes" / "cube.obj")
NO_DISPLAY = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}


def _serve(*args, cwd):
    return subprocess.run([sys.executable, "-m", "shadeview", "serve", *args], check=False, cwd=cwd, env=NO_DISPLAY,
                          capture_output=True, text=True, timeout=60)


def _one_error(r, text):
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert text in r.stderr, r.stderr


def test_bad_input_is_one_line_and_exit_2_before_any_socket(tmp_path):
    _one_error(_serve("missing.obj", cwd=tmp_path), "missing.obj: no such file")
    _one_error(_serve(CUBE, "--port", "70000", cwd=tmp_path), "--port must be between 0 and 65535")
    _one_error(_serve(CUBE, "--size", "0x5", cwd=tmp_path), "width and height must be positive")
    _one_error(_serve(CUBE, "--size", "100000x10", "--port", "0", cwd=tmp_path), "exceeds this GL's maximum")


def test_a_port_in_use_is_one_line_and_exit_2(tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        _one_error(_serve(CUBE, "--port", str(port), cwd=tmp_path), f"cannot listen on 127.0.0.1:{port}")


def _start(*args, cwd):
    proc = subprocess.Popen([sys.executable, "-m", "shadeview", "serve", CUBE, "--port", "0", "--size", "64x48",
                             *args], cwd=cwd, env=NO_DISPLAY, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    return proc, proc.stdout.readline().strip()


def test_no_display_needed_one_url_line_and_sigint_stops_it_cleanly(tmp_path):
    proc, url = _start(cwd=tmp_path)
    try:
        assert url.startswith("http://127.0.0.1:") and "/?token=" in url
        assert len(url.split("token=")[1]) >= 32
        with urllib.request.urlopen(url, timeout=10) as r:
            assert r.status == 200 and b"<canvas" in r.read()
            assert "frame-ancestors 'none'" in r.headers["Content-Security-Policy"]
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert out == "" and "Traceback" not in err
    assert "ssh -N -L" in err and err.strip().endswith("shadeview serve: stopped")


def test_listening_beyond_this_machine_warns(tmp_path):
    proc, url = _start("--host", "0.0.0.0", cwd=tmp_path)
    try:
        assert url.startswith(f"http://{socket.gethostname()}:")
        proc.terminate()
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0
    assert "warning: listening on 0.0.0.0" in err and "network" in err
