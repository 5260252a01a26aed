"""The soak's short run (benchmarks/soak.py, README "Limits"): `serve` kept busy for 20 s by tabs that connect,
orbit, press keys, flood and leave, while up to 160 meshes and textures pass through its one Renderer; no count may
grow past its plateau (the rule: ``soak.verdict``). Frame times are the benchmark's, not asserted here. The
GL's object count and the verdict are tested on their own first, each against a leak planted on purpose."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SOAK = ROOT / "benchmarks" / "soak.py"
SECONDS, SAMPLE_S, MESHES = 20, 1, 160


def load_soak():
    spec = importlib.util.spec_from_file_location("soak_benchmark", SOAK)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


soak = load_soak()


def test_the_census_counts_what_the_gl_holds_even_when_python_dropped_it(egl_renderer):
    counter = soak.GLCensus()
    ctx = egl_renderer.ctx
    with egl_renderer.current():
        before = counter.count()
        buffers = [ctx.buffer(reserve=64) for _ in range(5)]
        texture = ctx.texture((4, 4), 3)
        made = counter.count()
        for b in buffers[:3]:
            b.release()
        buffers[3:] = []  # dropped without a release: moderngl leaves the GL's object behind
        left = counter.count()
        texture.release()
        after = counter.count()
    assert made["buffers"] - before["buffers"] == 5 and made["textures"] - before["textures"] == 1
    assert left["buffers"] - before["buffers"] == 2  # the two dropped ones are still the GL's
    assert after["textures"] == before["textures"]


LINE_PROGRAM = ("#version 330\nin vec3 a_pos;\nvoid main() { gl_Position = vec4(a_pos * SCALE, 1.0); }\n",
                "#version 330\nout vec4 color;\nvoid main() { color = vec4(1.0); }\n")


def test_a_meshs_normal_lines_drawn_by_two_programs_leave_no_buffer_behind(egl_renderer):
    """The leak the soak found: a mesh's normals overlay drawn by a second program (another overlay key) made
    its buffer again under the same name, and the first one was never released."""
    from shadeview import make_primitive
    from shadeview.gpu.gpu_mesh import GpuMesh

    counter, ctx = soak.GLCensus(), egl_renderer.ctx
    mesh = make_primitive("icosphere", subdivisions=1)
    with egl_renderer.current():
        programs = [ctx.program(vertex_shader=LINE_PROGRAM[0].replace("SCALE", scale), fragment_shader=LINE_PROGRAM[1])
                    for scale in ("0.5", "0.25")]
        before = counter.count()["buffers"]
        gpu = GpuMesh(ctx, mesh)
        vaos = [gpu.lines_vao(p, 0.1) for p in programs]
        assert vaos[0] is not vaos[1] and counter.count()["buffers"] == before + 1  # one buffer, two vertex arrays
        gpu.release()
        after = counter.count()["buffers"]
        for p in programs:
            p.release()
    assert after == before


def _rows(series):
    return [{"t": i, "rss_mb": 300.0, "fds": 20, "probe_render_p95_ms": 10.0, "gl_textures": v}
            for i, v in enumerate(series)]


def test_the_verdict_passes_a_plateau_and_fails_a_steady_climb():
    noisy_plateau = [5, 40, 64, 50, 64, 58, 64, 61, 64, 60, 64, 64]
    assert soak.verdict(_rows(noisy_plateau))["counts_level_off"]
    climb = [5 + 10 * i for i in range(12)]  # a cache that keeps everything it is given
    v = soak.verdict(_rows(climb))
    assert not v["counts_level_off"] and not v["series"]["gl_textures"]["levels_off"]
    spike = noisy_plateau[:-2] + [120, 64]  # one sample caught mid-frame: the last third's median ignores it
    assert soak.verdict(_rows(spike))["counts_level_off"]
    assert not soak.verdict(_rows([1, 2]))["ok"]  # too few samples proves nothing


def test_the_frame_p95_verdict_takes_each_thirds_median_not_one_minute():
    rows = _rows([64] * 12)
    noisy = [40, 36, 50, 41, 39, 52, 44, 38, 51, 40, 37, 61]  # flat, its minutes apart by 1.7x at worst
    for row, ms in zip(rows, noisy):
        row["probe_render_p95_ms"] = ms
    v = soak.verdict(rows)
    assert v["p95_within"] and v["p95"]["start_ms"] == 41 and v["p95"]["end_ms"] == 40
    for row in rows[-3:]:  # the last third's frames slower by half
        row["probe_render_p95_ms"] *= 1.5
    assert not soak.verdict(rows)["p95_within"]


def test_nothing_grows_while_serve_is_kept_busy(egl_renderer, tmp_path):
    # Its own process: the servers' threads, sockets and second context stay out of the suite's.
    run = subprocess.run([sys.executable, str(SOAK), "--minutes", str(SECONDS / 60), "--sample-s", str(SAMPLE_S),
                          "--meshes", str(MESHES), "--size", "96x72", "--small", "--warm-up", "0.3",
                          "-o", str(tmp_path)], capture_output=True, text=True, timeout=180)
    assert (tmp_path / "soak.json").exists(), run.stderr[-2000:]
    result = json.loads((tmp_path / "soak.json").read_text())
    v, last = result["verdict"], result["samples"][-1]
    grown = {k: s for k, s in v["series"].items() if not s["levels_off"]}
    assert v["counts_level_off"], f"grew past its plateau: {grown}"
    # What the run did, so a run that did nothing cannot pass: every mesh drawn, tabs in and out, frames sent.
    assert last["meshes_fed"] >= 72  # two textures each: past the texture cache's 64 twice over
    assert last["tabs_opened"] >= 8 and last["tab_frames"] >= 50
    assert last["gl_programs"] > 0 and last["gl_textures"] >= last["cached_textures"] > 0
    assert last["tracebacks"] == 0, result["log_tail"]
    assert (tmp_path / "soak.md").exists() and (tmp_path / "soak.png").stat().st_size > 10_000


def test_overlays_on_a_scene_of_more_objects_than_the_mesh_cache_leave_no_buffer_behind(egl_renderer):
    """The second leak the soak found: the overlays' merged mesh, looked up before the objects were drawn, was
    evicted by them (a scene of more than MAX_CACHED_MESHES), and its lines went into a released mesh."""
    from shadeview import Camera, Object, Scene, make_primitive
    from shadeview.gpu.resources import MAX_CACHED_MESHES

    objects = []
    for k in range(MAX_CACHED_MESHES + 3):  # each its own mesh
        move = np.eye(4)
        move[:3, 3] = (k % 4 - 1.5) * 2.5, (k // 4 - 1) * 2.5, 0.0
        objects.append(Object(make_primitive("icosphere", subdivisions=1).transformed(move)))
    scene = Scene(objects=tuple(objects), camera=Camera(eye=(0.0, 0.0, 30.0), target=(0.0, 0.0, 0.0), fov=45))
    counter, r = soak.GLCensus(), egl_renderer
    target = r.offscreen(64, 48)
    counts = []
    for _ in range(4):
        r.draw(scene, "phong", target, (0, 0, 64, 48), wireframe=True, normals=0.1)
        with r.current():
            counts.append(counter.count()["buffers"])
    r.release_offscreen()
    assert r.objects_drawn == len(objects)  # every mesh drawn, so the cache held them all
    assert counts[1] == counts[2] == counts[3], counts
