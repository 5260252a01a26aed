"""`shadeview batch` and turntables: manifests, jobs, camera metadata, resuming, failures, executors."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
from PIL import Image

from conftest import ROOT, require


def _need_distributed():
    """Skips where dask[distributed] is missing, fails under SHADEVIEW_TEST_STRICT (CI installs it)."""
    import importlib.util

    require(importlib.util.find_spec("distributed") is not None, "needs dask[distributed] (the test extra installs it)")

MANIFEST = """
scene = "{mesh}"
out = "renders/"
outputs = ["color", "depth", "normal"]

[sweep]
shading = ["flat", "phong"]
orbit = {{ count = 3, elevation = 20 }}
lights = [
  [ {{ type = "ambient", intensity = 0.1 }}, {{ type = "directional", direction = [1, -1, -1], intensity = 1 }} ],
  [ {{ type = "ambient", intensity = 0.1 }}, {{ type = "point", position = [-2, 2, 3], intensity = 1 }} ],
]
"""
MESH = ROOT / "meshes" / "torus-48x24.obj"


def _scene_file(folder):
    p = folder / "scene.toml"
    p.write_text(f'[mesh]\npath = "{MESH}"\n[render]\nwidth = 64\nheight = 48\n')
    return p


def _manifest(folder, text=None, views=3):
    _scene_file(folder)
    p = folder / "batch.toml"
    p.write_text(text if text is not None else MANIFEST.format(mesh="scene.toml").replace("count = 3", f"count = {views}"))
    return p


def run(*args, cwd, env=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "shadeview", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, env={**os.environ, **(env or {})}, timeout=timeout)


def _files(folder):
    return {p.name: p.read_bytes() for p in sorted((folder / "renders").iterdir()) if p.is_file()}


def test_jobs_names_and_index(tmp_path):
    m = _manifest(tmp_path)
    r = run("batch", m, "--workers", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "batch: 12/12 jobs" in r.stderr and "jobs/s" in r.stderr and "s left" in r.stderr
    index = [json.loads(line) for line in (tmp_path / "renders" / "index.jsonl").read_text().splitlines()]
    assert [e["index"] for e in index] == list(range(12))
    assert index[0]["files"]["color"] == "00000_flat_orbit000_lights00.png"
    assert index[7]["files"]["depth"] == "00007_phong_orbit000_lights01_depth.npy"
    assert [(e["shading"], e["orbit"], e["lights_set"]) for e in index[:3]] == [("flat", 0, 0), ("flat", 0, 1), ("flat", 1, 0)]
    for e in index:
        for name in e["files"].values():
            assert (tmp_path / "renders" / name).exists()
        assert e["lights"][1]["type"] == ("directional" if e["lights_set"] == 0 else "point")
        assert np.asarray(e["K"]).shape == (3, 3) and np.asarray(e["Rt"]).shape == (3, 4)
    eyes = np.array([e["camera"]["eye"] for e in index if e["lights_set"] == 0 and e["shading"] == "flat"])
    dist = np.linalg.norm(eyes, axis=1)
    np.testing.assert_allclose(dist, dist[0])  # one circle around the target
    np.testing.assert_allclose(eyes[:, 1] / dist, np.sin(np.radians(20)), atol=1e-9)


def test_opencv_cameras_project_vertices_onto_the_depth_and_silhouette(tmp_path):
    m = _manifest(tmp_path)
    assert run("batch", m, cwd=tmp_path).returncode == 0
    from shadeview import load_mesh

    mesh = load_mesh(MESH)
    for e in (json.loads(line) for line in (tmp_path / "renders" / "index.jsonl").read_text().splitlines()):
        depth = np.load(tmp_path / "renders" / e["files"]["depth"])
        K, Rt = np.asarray(e["K"]), np.asarray(e["Rt"])
        cam = mesh.positions @ Rt[:, :3].T + Rt[:, 3]
        uv = cam @ K.T
        u, v = uv[:, 0] / uv[:, 2], uv[:, 1] / uv[:, 2]
        px, py = np.rint(u).astype(int), np.rint(v).astype(int)
        inside = (px >= 0) & (px < e["width"]) & (py >= 0) & (py < e["height"])
        assert inside.mean() > 0.9
        seen = depth[py[inside], px[inside]]
        z = cam[inside, 2]
        visible = np.abs(seen - z) < 0.02 * z
        assert visible.mean() > 0.3, e["index"]  # the front half of the torus lands on its own depth
        # Back-projecting every covered pixel with K⁻¹ and [R|t] lands on the torus itself.
        ys, xs = np.nonzero(depth > 0)
        d = depth[ys, xs].astype(float)
        rays = np.linalg.inv(K) @ np.stack([xs, ys, np.ones_like(xs)]).astype(float)
        world = ((rays * d).T - Rt[:, 3]) @ Rt[:, :3]
        ring = np.hypot(world[:, 0], world[:, 2]) - 1.0
        off_surface = np.abs(np.hypot(ring, world[:, 1]) - 0.35)
        assert np.percentile(off_surface, 99) < 0.01 and np.median(off_surface) < 0.003, e["index"]
        # Every vertex falls on the silhouette, or within a pixel of it.
        covered = depth > 0
        grown = covered.copy()
        for axis in (0, 1):
            for step in (1, -1):
                grown |= np.roll(covered, step, axis=axis)
        assert grown[py[inside], px[inside]].all()


def test_resume_skips_done_jobs_and_a_killed_batch_finishes_identically(tmp_path):
    # 48 jobs, so that the kill lands midway even on a fast machine.
    clean = tmp_path / "clean"
    clean.mkdir()
    assert run("batch", _manifest(clean, views=12), "--workers", "2", cwd=clean).returncode == 0
    want = _files(clean)

    work = tmp_path / "work"
    work.mkdir()
    m = _manifest(work, views=12)
    proc = subprocess.Popen([sys.executable, "-m", "shadeview", "batch", str(m), "--workers", "1"], cwd=work,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(list((work / "renders" / ".batch").glob("*.json"))) < 4:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = len(list((work / "renders" / ".batch").glob("0*.json")))
    assert 0 < done_before < 48
    r = run("batch", m, "--workers", "2", cwd=work)
    assert r.returncode == 0, r.stderr
    assert f"{done_before} already done" in r.stderr or f"{done_before + 1} already done" in r.stderr
    got = _files(work)
    assert sorted(got) == sorted(want)
    assert all(got[k] == want[k] for k in want), "a resumed batch must give a clean run's bytes"
    assert not [p for p in (work / "renders").iterdir() if p.name.startswith(".shadeview-")]
    r = run("batch", m, cwd=work)
    assert "48 already done, 0 to render" in r.stderr
    # A changed manifest makes the old records stale: those jobs render again.
    m.write_text(m.read_text().replace("elevation = 20", "elevation = 35"))
    r = run("batch", m, "--workers", "2", cwd=work)
    assert "0 already done, 48 to render" in r.stderr and r.returncode == 0
    r = run("batch", m, "--force", cwd=work)
    assert "0 already done, 48 to render" in r.stderr and r.returncode == 0


def test_a_failing_job_is_recorded_and_the_others_go_on(tmp_path):
    m = _manifest(tmp_path)
    assert run("batch", m, "--workers", "2", cwd=tmp_path).returncode == 0
    (tmp_path / "renders" / "00003_flat_orbit001_lights01.png").unlink()
    (tmp_path / "renders" / "00003_flat_orbit001_lights01.png").mkdir()  # job 3 cannot write its picture
    r = run("batch", m, "--workers", "2", "--force", cwd=tmp_path)
    assert r.returncode == 1
    assert "1 of 12 jobs failed" in r.stderr and "job 00003" in r.stderr
    record = json.loads((tmp_path / "renders" / ".batch" / "00003.failed.json").read_text())
    assert "00003_flat_orbit001_lights01.png" in record["error"]
    index = (tmp_path / "renders" / "index.jsonl").read_text().splitlines()
    assert len(index) == 11


def test_a_crashed_worker_is_replaced(tmp_path):
    m = _manifest(tmp_path)
    r = run("batch", m, "--workers", "2", cwd=tmp_path, env={"SHADEVIEW_TEST_CRASH_JOB": "5"})
    assert r.returncode == 1 and "job 00005: the worker process crashed" in r.stderr, r.stderr
    index = (tmp_path / "renders" / "index.jsonl").read_text().splitlines()
    assert len(index) == 11
    record = json.loads((tmp_path / "renders" / ".batch" / "00005.failed.json").read_text())
    assert "crashed" in record["error"]
    r = run("batch", m, cwd=tmp_path)  # without the fault the batch completes
    assert r.returncode == 0 and "11 already done, 1 to render" in r.stderr


def test_dask_gives_the_same_bytes_as_the_local_pool(tmp_path):
    _need_distributed()
    local, dask = tmp_path / "local", tmp_path / "dask"
    for folder, args in ((local, ["--workers", "2"]), (dask, ["--executor", "dask", "--workers", "2"])):
        folder.mkdir()
        # The LocalCluster's scratch space goes in the test's folder, not the system's temporary one.
        r = run("batch", _manifest(folder), *args, cwd=folder, timeout=600,
                env={"DASK_TEMPORARY_DIRECTORY": str(tmp_path / "scratch")})
        assert r.returncode == 0, r.stderr[-2000:]
    a, b = _files(local), _files(dask)
    names = [n for n in a if n != "index.jsonl"]
    assert len(names) == 36 and all(a[n] == b[n] for n in names)


def test_each_local_worker_gets_its_share_of_the_raster_threads(tmp_path, monkeypatch):
    from shadeview.batch.executors import host_cores, run_local
    from shadeview.batch.jobs import Keys, expand
    from shadeview.batch.manifest import load_manifest
    from shadeview.batch.output import Output

    monkeypatch.delenv("LP_NUM_THREADS", raising=False)  # the share is ours to choose, not the caller's
    m = load_manifest(_manifest(tmp_path))
    base = m.base_scene()
    output = Output(m.out, m.path)
    output.claim()
    jobs = [expand(m, base)[i] for i in range(4)]
    try:
        for workers in (1, 2):
            results = []
            run_local(m, jobs, Keys(m, base), workers, "auto", results.append, output)
            assert all(r["ok"] for r in results)
            threads = {r["raster_threads"] for r in results}
            if threads != {0}:  # 0: not llvmpipe (a GPU driver), which starts no raster threads of its own
                assert threads == {max(1, host_cores() // workers)}, (workers, threads)
    finally:
        output.release()


def _port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for(predicate, what, timeout=120):
    deadline = time.time() + timeout
    while not predicate():
        if time.time() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


def _inputs(folder, out, views):
    """A manifest, its scene and its mesh, all in ``folder``, writing to ``out`` elsewhere."""
    folder.mkdir()
    shutil.copy(MESH, folder / "torus.obj")
    (folder / "scene.toml").write_text('[mesh]\npath = "torus.obj"\n[render]\nwidth = 64\nheight = 48\n')
    text = MANIFEST.format(mesh="scene.toml").replace("count = 3", f"count = {views}")
    (folder / "batch.toml").write_text(text.replace('out = "renders/"', f'out = "{out}"'))
    return folder / "batch.toml"


def test_dask_cluster_without_a_shared_filesystem_survives_lost_inputs_and_a_killed_worker(tmp_path):
    _need_distributed()
    views = 16  # 64 jobs: enough that the worker dies mid-run
    want_dir = tmp_path / "local-out"
    r = run("batch", _inputs(tmp_path / "local-in", want_dir, views), "--workers", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    want = {p.name: p.read_bytes() for p in want_dir.iterdir() if p.is_file() and p.name != "index.jsonl"}
    assert len(want) == 64 * 3

    inputs, out = tmp_path / "inputs", tmp_path / "dask-out"
    manifest = _inputs(inputs, out, views)
    port = _port()
    address = f"tcp://127.0.0.1:{port}"
    procs, logs = [], contextlib.ExitStack()
    # Scratch space in the test's folder, not the system's /tmp; the raster share is the batch's to choose.
    scratch = {**{k: v for k, v in os.environ.items() if k != "LP_NUM_THREADS"},
               "DASK_TEMPORARY_DIRECTORY": str(tmp_path / "scratch")}

    def start(name, *args):
        home = tmp_path / name  # each process in a folder of its own, as on a host of its own
        home.mkdir()
        log = logs.enter_context(open(tmp_path / f"{name}.log", "w"))  # noqa: SIM115 - open while it runs
        procs.append(subprocess.Popen([sys.executable, "-m", "dask", *args], cwd=home, stdout=log,
                                      stderr=subprocess.STDOUT, start_new_session=True, env=scratch))
        return procs[-1]

    try:
        start("scheduler", "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard")
        workers = [start(f"worker{i}", "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                         "--local-directory", str(tmp_path / f"scratch{i}")) for i in range(2)]
        _wait_for(lambda: all("Registered to" in (tmp_path / f"worker{i}.log").read_text() for i in range(2)),
                  "two dask workers")
        batch_log = logs.enter_context(open(tmp_path / "batch.log", "w"))  # noqa: SIM115 - open while it runs
        batch = subprocess.Popen([sys.executable, "-m", "shadeview", "batch", str(manifest), "--executor", "dask",
                                  "--scheduler", address], cwd=tmp_path, stdout=batch_log, stderr=subprocess.STDOUT,
                                 env=scratch)
        records = lambda: len(list((out / ".batch").glob("0*.json")))
        _wait_for(lambda: (out / ".batch").exists() and records() >= 1, "the first record")
        shutil.rmtree(inputs)  # manifest, scene and mesh: gone from every host
        _wait_for(lambda: records() >= 4, "four records")
        workers[0].kill()
        killed_at = records()
        assert killed_at < 64 and batch.poll() is None, "the worker must die mid-run"
        assert batch.wait(timeout=300) == 0, (tmp_path / "batch.log").read_text()[-3000:]
        from distributed import Client

        from shadeview.batch.executors import host_cores

        with Client(address, timeout=30) as client:  # the survivor got its share when two shared the host
            shares = client.run(lambda: os.environ.get("LP_NUM_THREADS"))
        assert list(shares.values()) == [str(max(1, host_cores() // 2))]
    finally:
        for p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
        logs.close()
    assert not inputs.exists()
    got = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != "index.jsonl"}
    assert sorted(got) == sorted(want)
    assert all(got[n] == want[n] for n in want), "Dask must give the local pool's bytes"
    index = [json.loads(line) for line in (out / "index.jsonl").read_text().splitlines()]
    assert [e["index"] for e in index] == list(range(64))
    assert not [p for p in out.iterdir() if p.name.startswith(".shadeview-")]
    for i in range(2):  # the workers wrote nothing of their own
        assert not list((tmp_path / f"worker{i}").iterdir())


@pytest.mark.parametrize("text, message", [
    ('scene = "scene.toml"\nout = "r"\n[sweep]\nshading = ["toon"]\n', "sweep.shading[0]: unknown value 'toon'"),
    ('scene = "scene.toml"\nout = "r"\n[sweep]\norbit = { count = 0 }\n', "sweep.orbit.count: must be between 1"),
    ('scene = "scene.toml"\nout = "r"\n[sweep]\nlights = [[{ type = "spto", intensity = 1 }]]\n',
     "sweep.lights[0][0].type: unknown value 'spto'"),
    ('scene = "scene.toml"\nout = "r"\nouputs = ["color"]\n', "ouputs: unknown key (did you mean 'outputs'?)"),
    ('scene = "scene.toml"\nout = "r"\nformat = "jpg"\n', "format: unknown value 'jpg'"),
    ('scene = "missing.toml"\nout = "r"\n', "missing.toml: no such file"),
])
def test_bad_manifests_exit_2_naming_the_key(tmp_path, text, message):
    m = _manifest(tmp_path, text)
    r = run("batch", m, cwd=tmp_path)
    assert r.returncode == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "r").exists()


def test_an_unwritable_output_fails_before_any_job(tmp_path):
    m = _manifest(tmp_path)
    (tmp_path / "renders").write_text("a file where the folder should be")
    r = run("batch", m, cwd=tmp_path)
    assert r.returncode == 2 and "renders: exists and is not a folder" in r.stderr


def _box(tmp_path):
    """A 2 × 1 × 0.5 box off the origin: no turn of it looks like another."""
    import trimesh

    path = tmp_path / "box.obj"
    trimesh.creation.box(extents=(2.0, 1.0, 0.5)).apply_translation((0.3, 0.0, 0.1)).export(path)
    return path


@pytest.mark.parametrize("suffix", [".gif", ".webp", ".png"])
def test_turntables(tmp_path, suffix):
    out = tmp_path / f"spin{suffix}"
    r = run("render", _box(tmp_path), "--turntable", "12", "--size", "40x32", "-o", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "turntable: [" in r.stderr and "12/12" in r.stderr
    im = Image.open(out)
    assert im.n_frames == 12 and im.size == (40, 32)
    assert im.info.get("loop", 0) == 0  # forever
    frames = []
    for i in range(12):
        im.seek(i)
        im.load()  # WebP reports a frame's duration once it is decoded
        assert im.info.get("duration") == 40, i  # 25 frames a second
        frames.append(np.asarray(im.convert("RGB")).astype(int))
    assert np.abs(frames[0] - frames[3]).max() > 30  # the object turns
    r = run("render", MESH, "--turntable", "12", "-o", tmp_path / "spin.npy", cwd=tmp_path)
    assert r.returncode == 2 and "--turntable writes .gif, .webp or .png" in r.stderr


def test_a_turntable_turns_the_lights_with_the_camera():
    from shadeview import PointLight, Scene, SpotLight, make_primitive
    from shadeview.cli import turntable_scene

    scene = Scene.from_mesh(make_primitive("torus"), lights=(
        PointLight((2.0, 1.0, 3.0), 1.0), SpotLight((0.0, 3.0, 1.0), (0.0, -1.0, -0.2), 1.0, cutoff=30)))
    spun = turntable_scene(scene, 1.1)
    t = np.asarray(scene.camera.target)
    for before, after in zip(scene.lights, spun.lights):
        # Light and eye keep their places relative to each other and to the target.
        np.testing.assert_allclose(np.linalg.norm(np.subtract(after.position, spun.camera.eye)),
                                   np.linalg.norm(np.subtract(before.position, scene.camera.eye)), rtol=1e-12)
        np.testing.assert_allclose(np.dot(np.subtract(after.position, t), np.subtract(spun.camera.eye, t)),
                                   np.dot(np.subtract(before.position, t), np.subtract(scene.camera.eye, t)), rtol=1e-12)
    assert not np.allclose(spun.camera.eye, scene.camera.eye)
    np.testing.assert_allclose(np.dot(spun.lights[1].direction, np.subtract(spun.camera.eye, t)),
                               np.dot(scene.lights[1].direction, np.subtract(scene.camera.eye, t)), rtol=1e-12)
