"""One real window: Xvfb plus xdotool drive `shadeview view` as a user would."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
from PIL import Image

from conftest import ROOT, require


def _need(tool: str) -> str:
    path = shutil.which(tool)
    require(path is not None, f"needs {tool} for a real X display (apt-get install xvfb xdotool)")
    return path


@pytest.fixture
def display():
    xvfb = _need("Xvfb")
    _need("xdotool")
    for n in range(71, 99):
        if not os.path.exists(f"/tmp/.X11-unix/X{n}") and not os.path.exists(f"/tmp/.X{n}-lock"):
            break
    proc = subprocess.Popen([xvfb, f":{n}", "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 15
    while not os.path.exists(f"/tmp/.X11-unix/X{n}"):
        assert proc.poll() is None and time.time() < deadline, "Xvfb did not start"
        time.sleep(0.05)
    yield f":{n}"
    proc.terminate()
    proc.wait(10)


def _xdotool(display, *args, timeout=20):
    return subprocess.run(["xdotool", *args], env={**os.environ, "DISPLAY": display}, capture_output=True,
                          text=True, timeout=timeout)


def _cpu_seconds(pid: int) -> float:
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _wait_for(predicate, timeout=20.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def _launch(display, tmp_path, mesh: str, size: str):
    """`shadeview view` on a project mesh in a real window: (process, window id, screenshot), where
    ``screenshot(*keys)`` presses the keys, then D (no notice in the picture) and S, and returns the saved PNG."""
    env = {**os.environ, "DISPLAY": display}
    viewer = subprocess.Popen([sys.executable, "-m", "shadeview", "view", str(ROOT / "meshes" / mesh), "--size", size],
                              cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    found = _xdotool(display, "search", "--sync", "--onlyvisible", "--name", "shadeview")
    if found.returncode != 0:
        viewer.kill()
        raise AssertionError(found.stderr)
    window = found.stdout.split()[0]
    shots = []

    def screenshot(*keys):
        _xdotool(display, "key", "--window", window, *keys, "d", "s")
        assert _wait_for(lambda: len(list(tmp_path.glob("shadeview-*.png"))) > len(shots)), viewer.stderr
        newest = sorted(set(tmp_path.glob("shadeview-*.png")) - set(shots), key=os.path.getmtime)[-1]
        shots.append(newest)
        time.sleep(0.3)
        return np.asarray(Image.open(newest))

    return viewer, window, screenshot


def test_keys_through_the_x_server_change_the_screenshot_and_q_quits(display, tmp_path):
    env = {**os.environ, "DISPLAY": display}
    viewer = subprocess.Popen([sys.executable, "-m", "shadeview", "view", str(ROOT / "meshes" / "icosphere-3.obj"),
                               "--shading", "flat", "--size", "320x240"], cwd=tmp_path, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        found = _xdotool(display, "search", "--sync", "--onlyvisible", "--name", "shadeview")
        assert found.returncode == 0, found.stderr
        window = found.stdout.split()[0]
        shots = []
        for keys in (["s"], ["g", "s"], ["p", "s"]):
            for key in keys:
                _xdotool(display, "key", "--window", window, key)
            assert _wait_for(lambda: len(list(tmp_path.glob("shadeview-*.png"))) > len(shots)), viewer.stderr
            newest = sorted(set(tmp_path.glob("shadeview-*.png")) - set(shots), key=os.path.getmtime)[-1]
            shots.append(newest)
            time.sleep(0.2)  # the file is renamed into place whole; give the viewer a beat between keys
        images = [np.asarray(Image.open(p)).astype(int) for p in shots]
        assert all(img.shape == (240, 320, 3) for img in images)
        for a, b in ((0, 1), (1, 2), (0, 2)):
            assert np.abs(images[a] - images[b]).max() > 20, f"screenshots {a} and {b} should differ"

        # Idle costs nothing: a window left alone for 5 s uses almost no CPU.
        before = _cpu_seconds(viewer.pid)
        time.sleep(5.0)
        idle = _cpu_seconds(viewer.pid) - before
        # Drawing one frame here costs ~20 ms, so a viewer that redrew even a few
        # times a second would exceed this; waking twice a second to check shaders does not.
        assert idle < 0.5, f"the idle viewer used {idle:.2f} s of CPU in 5 s"

        _xdotool(display, "key", "--window", window, "q")
        assert viewer.wait(20) == 0, viewer.stderr.read()
        printed = viewer.stdout.read().split()
        assert [os.path.basename(p) for p in printed] == [p.name for p in shots]
    finally:
        if viewer.poll() is None:
            viewer.kill()
            viewer.wait()


def test_no_display_explains_and_points_to_render(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = subprocess.run([sys.executable, "-m", "shadeview", "view", str(ROOT / "meshes" / "cube.obj")], cwd=tmp_path,
                       env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "needs a display" in r.stderr and "shadeview render" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_a_bad_file_fails_before_any_window(tmp_path):
    r = subprocess.run([sys.executable, "-m", "shadeview", "view", "missing.obj"], cwd=tmp_path,
                       env={**os.environ, "DISPLAY": ":999"}, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "missing.obj: no such file" in r.stderr


def test_the_headlight_follows_a_real_orbit_and_the_top_view_key(display, tmp_path):
    """A torus is the same from behind, so under the headlight the half-turned view is as bright as the
    first; with the lights left in the world (E) it goes dark. From the top (8) it is a round ring."""
    viewer, window, screenshot = _launch(display, tmp_path, "torus-48x24.obj", "320x240")
    try:
        _xdotool(display, "key", "--window", window, "z")  # no gizmo in the pictures

        def shot():
            return screenshot().astype(float).mean(axis=-1)

        def half_turn():
            for _ in range(2):  # centre to the right edge: a quarter turn each
                _xdotool(display, "mousemove", "--window", window, "160", "120", "mousedown", "1")
                for x in range(170, 320, 10):
                    _xdotool(display, "mousemove", "--window", window, str(x), "120")
                    time.sleep(0.02)
                _xdotool(display, "mousemove", "--window", window, "319", "120", "mouseup", "1")
                time.sleep(0.2)

        def lit(g):  # the mean over the torus, its ambient-only side (about 9/255) included
            return g[g > 3].mean()

        first = shot()
        half_turn()
        behind = shot()
        assert abs(lit(behind) - lit(first)) < 0.15 * lit(first), (lit(first), lit(behind))
        _xdotool(display, "key", "--window", window, "r", "e")  # back to the start, lights stay in the world
        half_turn()
        dark = shot()
        assert lit(dark) < 0.6 * lit(behind), (lit(dark), lit(behind))
        _xdotool(display, "key", "--window", window, "8")
        top = shot()
        ys, xs = np.nonzero(top > 3)  # ambient alone gives about 9/255: the unlit side still counts as the torus
        assert abs((xs.max() - xs.min()) - (ys.max() - ys.min())) <= 3, (xs.min(), xs.max(), ys.min(), ys.max())
        assert top[120, 160] <= 3  # the hole in the middle shows the black background
        fy, fx = np.nonzero(first > 3)
        assert (fx.max() - fx.min()) - (fy.max() - fy.min()) > 20
        _xdotool(display, "key", "--window", window, "q")
        assert viewer.wait(20) == 0, viewer.stderr.read()
    finally:
        if viewer.poll() is None:
            viewer.kill()
            viewer.wait()


def test_the_inspector_follows_a_real_pointer(display, tmp_path):
    """I, then the X server's pointer over the sphere: the arrows at the point and the panel of terms appear in
    the screenshot; V shows a term alone in place of the picture."""
    viewer, window, screenshot = _launch(display, tmp_path, "icosphere-3.obj", "480x360")
    try:
        def shot(*keys):
            return screenshot(*keys).astype(int)

        _xdotool(display, "mousemove", "--window", window, "250", "150")
        plain = shot("z")
        inspected = shot("i")
        changed = np.abs(inspected - plain).max(axis=-1) > 40
        assert changed[100:200, 200:300].sum() > 30, "no arrows at the pointer"
        assert changed[240:, :].sum() > 2000, "no panel of terms at the bottom"
        _xdotool(display, "mousemove", "--window", window, "200", "120")
        moved = shot()
        assert np.abs(moved - inspected).max() > 40  # the inspector followed the pointer
        ambient = shot("i", "v")
        assert ambient.mean() < plain.mean()  # the ambient term alone is darker than the picture
        _xdotool(display, "key", "--window", window, "q")
        assert viewer.wait(20) == 0, viewer.stderr.read()
    finally:
        if viewer.poll() is None:
            viewer.kill()
            viewer.wait()
