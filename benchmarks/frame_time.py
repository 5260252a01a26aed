"""Steady-state frame time of shadeview against hand-written moderngl and pyrender.

What one frame is: clear, draw, and read the colour back into a float32
(H, W, 3) numpy array. The read-back is a synchronous ``glReadPixels``, so a
frame's time includes the GL finishing its work. shadeview draws with
``Renderer.render`` (RGBA32F + 24-bit depth renderbuffers, no MSAA, no
culling, ``fbo.read_into(out, components=3, dtype="f4")`` into a new array).

What is compared, per mesh, in one process and one EGL context:

* shadeview flat, gouraud and phong, through ``Renderer.render``;
* "bare" moderngl programs written inline below, with none of shadeview's
  machinery but the same data (positions relative to the centre, float32
  vertex normals, uint32 indices), camera matrix, target and read-back:
  unlit (the floor), per-vertex Gouraud and per-pixel Phong with the scene's
  ambient + one point light;
* diagnostics that explain the gaps: every program drawn into a 1x1 target
  (vertex work and binning only), shadeview's own GLSL driven by the bare
  host loop, and the pieces of flat shading (``gl_PrimitiveID``, a texel fetch);
* optionally pyrender 0.1.45 (``--pyrender-python``), in worker processes of
  its own venv: OSMesa (default framebuffer, no MSAA) and EGL (pyrender's
  fixed 4x MSAA, colour and depth read back).

How: every variant's frames are interleaved round-robin (the start of the
round rotates each round), so the machine's noise falls on all of them alike;
each gets >= 5 warm-up frames, then the median of >= 30 frames is reported,
with the ratios of medians. The pyrender workers time their own frames, so
the pipe to them is not counted.

First frame: a fresh subprocess per figure times ``Renderer()`` plus the
first ``render`` (compile, upload, draw, read back; not Python's imports or
mesh loading), once with Mesa's disk shader cache disabled
(MESA_SHADER_CACHE_DISABLE=true, "cold") and once with the default cache
after a priming run ("warm").

    python benchmarks/frame_time.py -o benchmarks --pyrender-python /tmp/pyr/bin/python

regenerates frame_time.json and frame_time.md. Progress goes to stderr.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import moderngl
import numpy as np

import shadeview
from shadeview.renderer import view_for
from shadeview.shaderlib import assemble
from shadeview.variants import key_for, light_uniforms

HERE = Path(__file__).resolve().parent
DEFAULT_BUNNY = HERE.parent.parent / "shared" / "meshes" / "stanford-bunny.obj"
MESH_KEYS = ("bunny", "ico5", "ico7")
SHADINGS = ("flat", "gouraud", "phong")
FLIP_Y = np.diag([1.0, -1.0, 1.0, 1.0])  # shadeview draws upside down so the read-back needs no flip


def log(*parts) -> None:
    print(*parts, file=sys.stderr, flush=True)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", type=Path, help="folder for frame_time.json and frame_time.md")
    p.add_argument("--size", default="1920x1080", help="frame size WxH (default 1920x1080)")
    p.add_argument("--frames", type=int, default=31, help="timed frames per variant (default 31)")
    p.add_argument("--warmup", type=int, default=5, help="warm-up frames per variant (default 5)")
    p.add_argument("--quick", action="store_true", help="512x512, few frames: a smoke run of ~30 s")
    p.add_argument("--meshes", default=",".join(MESH_KEYS), help=f"comma-separated subset of {','.join(MESH_KEYS)}")
    p.add_argument("--bunny", type=Path, default=DEFAULT_BUNNY, help="path of stanford-bunny.obj")
    p.add_argument("--pyrender-python", help="Python of a venv with pyrender 0.1.45 (skipped when absent)")
    p.add_argument("--first-frame-repeats", type=int, default=3, help="fresh processes per first-frame figure")
    p.add_argument("--no-first-frame", action="store_true", help="skip the first-frame subprocesses")
    p.add_argument("--first-frame-child", metavar="MESH", help=argparse.SUPPRESS)
    p.add_argument("--shading", default="phong", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.quick:
        args.size, args.frames, args.warmup, args.first_frame_repeats = "512x512", 6, 2, 1
    args.width, args.height = (int(v) for v in args.size.lower().split("x"))
    args.meshes = [m for m in args.meshes.split(",") if m]
    unknown = set(args.meshes) - set(MESH_KEYS)
    if unknown:
        p.error(f"unknown mesh {', '.join(sorted(unknown))}")
    return args


# --- meshes and scenes ----------------------------------------------------------

MESH_LABELS = {"bunny": "Stanford bunny, 69,451 tris", "ico5": "icosphere s=5, 20,480 tris",
               "ico7": "icosphere s=7, 327,680 tris"}


def load(key: str, bunny: Path) -> shadeview.Mesh:
    if key == "bunny":
        return shadeview.load_mesh(bunny)
    return shadeview.make_primitive("icosphere", subdivisions=int(key[3:]))


def make_scene(mesh: shadeview.Mesh, width: int, height: int) -> shadeview.Scene:
    scene = shadeview.Scene.from_mesh(mesh).with_overrides(width=width, height=height)
    kinds = sorted(type(light).__name__ for light in scene.lights)
    assert kinds == ["AmbientLight", "PointLight"], kinds  # what the bare programs implement
    return scene


def timed(fn: Callable[[], object]) -> Callable[[], float]:
    def run() -> float:
        t0 = time.perf_counter()
        fn()
        return time.perf_counter() - t0

    return run


@dataclass
class Variant:
    name: str
    group: str  # shadeview | bare | pyrender | diagnostic
    desc: str
    frame: Callable[[], float]  # renders one frame, returns its seconds


# --- bare moderngl programs -----------------------------------------------------

VS_POS = """#version 330 core
uniform mat4 u_mvp;
in vec3 a_pos;
void main() { gl_Position = u_mvp * vec4(a_pos, 1.0); }
"""
FS_UNLIT = """#version 330 core
out vec4 f_color;
void main() { f_color = vec4(0.8, 0.8, 0.8, 1.0); }
"""
LIGHT = """
uniform vec3 u_light;    // point light, intensity 1, no attenuation
uniform vec3 u_eye;
uniform vec3 u_ambient;  // ka * ambient intensity
uniform vec3 u_kd;
uniform vec3 u_ks;
uniform float u_shininess;
vec3 shade(vec3 P, vec3 N) {
    vec3 L = normalize(u_light - P);
    float d = max(dot(N, L), 0.0);
    float s = d > 0.0 ? pow(max(dot(reflect(-L, N), normalize(u_eye - P)), 0.0), u_shininess) : 0.0;
    return u_ambient + u_kd * d + u_ks * s;
}
"""
VS_PHONG = """#version 330 core
uniform mat4 u_mvp;
in vec3 a_pos;
in vec3 a_normal;
out vec3 v_pos;
out vec3 v_normal;
void main() { gl_Position = u_mvp * vec4(a_pos, 1.0); v_pos = a_pos; v_normal = a_normal; }
"""
FS_PHONG = """#version 330 core
in vec3 v_pos;
in vec3 v_normal;
out vec4 f_color;
""" + LIGHT + """
void main() { f_color = vec4(clamp(shade(v_pos, normalize(v_normal)), 0.0, 1.0), 1.0); }
"""
VS_GOURAUD = """#version 330 core
uniform mat4 u_mvp;
in vec3 a_pos;
in vec3 a_normal;
out vec3 v_color;
""" + LIGHT + """
void main() { gl_Position = u_mvp * vec4(a_pos, 1.0); v_color = shade(a_pos, a_normal); }
"""
FS_GOURAUD = """#version 330 core
in vec3 v_color;
out vec4 f_color;
void main() { f_color = vec4(clamp(v_color, 0.0, 1.0), 1.0); }
"""
# Diagnostics for flat shading: reading gl_PrimitiveID alone, then flat.frag's
# texel fetch of a per-facet colour by gl_PrimitiveID.
FS_PRIMID = """#version 330 core
out vec4 f_color;
void main() { f_color = vec4(vec3(float(gl_PrimitiveID & 255) / 255.0), 1.0); }
"""
FS_FACE_FETCH = """#version 330 core
uniform sampler2D u_face;
out vec4 f_color;
void main() {
    int w = textureSize(u_face, 0).x;
    f_color = vec4(texelFetch(u_face, ivec2(gl_PrimitiveID % w, gl_PrimitiveID / w), 0).rgb, 1.0);
}
"""
BARE_PROGRAMS = {  # name: (vertex shader, fragment shader, attributes)
    "unlit": (VS_POS, FS_UNLIT, ("a_pos",)),
    "gouraud": (VS_GOURAUD, FS_GOURAUD, ("a_pos", "a_normal")),
    "phong": (VS_PHONG, FS_PHONG, ("a_pos", "a_normal")),
    "primid": (VS_POS, FS_PRIMID, ("a_pos",)),
    "facefetch": (VS_POS, FS_FACE_FETCH, ("a_pos",)),
}
FACE_TEXTURE_WIDTH = 2048


def bare_light_values(scene: shadeview.Scene) -> dict[str, np.ndarray]:
    origin = scene.mesh.center
    ambient, point = sorted(scene.lights, key=lambda l: type(l).__name__)
    assert point.intensity == (1.0, 1.0, 1.0) and point.attenuation == (1.0, 0.0, 0.0)
    m = scene.material
    return {"u_light": np.subtract(point.position, origin), "u_eye": np.subtract(scene.camera.eye, origin),
            "u_ambient": np.multiply(m.ka, ambient.intensity), "u_kd": m.kd, "u_ks": m.ks,
            "u_shininess": m.shininess}


def face_colors(scene: shadeview.Scene) -> np.ndarray:
    """Each facet's colour lit at its centroid, the bare equivalent of face.vert (host numpy)."""
    u = bare_light_values(scene)
    mesh = scene.mesh
    p = mesh.positions[mesh.faces].mean(axis=1) - mesh.center
    n = mesh.face_normals
    unit = lambda v: v / np.linalg.norm(v, axis=1, keepdims=True)
    L, V = unit(u["u_light"] - p), unit(u["u_eye"] - p)
    d = np.maximum((n * L).sum(1), 0.0)
    r = 2.0 * (n * L).sum(1, keepdims=True) * n - L
    s = np.where(d > 0, np.maximum((r * V).sum(1), 0.0) ** u["u_shininess"], 0.0)
    return np.clip(u["u_ambient"] + np.outer(d, u["u_kd"]) + np.outer(s, u["u_ks"]), 0, 1)


class Bare:
    """Hand-written moderngl drawing of one mesh: shadeview's data, camera, target and read-back."""

    def __init__(self, ctx: moderngl.Context, scene: shadeview.Scene, width: int, height: int):
        self.ctx, self.size = ctx, (width, height)
        mesh = scene.mesh
        self.mvp = (FLIP_Y @ view_for(scene, width, height).mvp).T.astype("f4").tobytes()
        with ctx:
            self.buffers = {"a_pos": ctx.buffer((mesh.positions - mesh.center).astype("f4")),
                            "a_normal": ctx.buffer(mesh.vertex_normals.astype("f4"))}
            self.index = ctx.buffer(mesh.faces.astype("u4"))
            self.fbo = ctx.framebuffer([ctx.renderbuffer((width, height), 4, dtype="f4")],
                                       ctx.depth_renderbuffer((width, height)))
            self.face_tex = self._face_texture(face_colors(scene))
            self.programs, self.vaos, self.mvps = {}, {}, {}
            lights = bare_light_values(scene)
            for name, (vs, fs, attrs) in BARE_PROGRAMS.items():
                prog = self.programs[name] = ctx.program(vertex_shader=vs, fragment_shader=fs)
                for uname, value in lights.items():
                    if uname in prog:
                        prog[uname].write(np.asarray(value, "f4").tobytes())
                self.vaos[name] = self.vao(prog, attrs)

    def _face_texture(self, colors: np.ndarray) -> moderngl.Texture:
        w = min(len(colors), FACE_TEXTURE_WIDTH)
        h = -(-len(colors) // w)
        data = np.zeros((w * h, 3), "f4")
        data[: len(colors)] = colors
        tex = self.ctx.texture((w, h), 3, data.tobytes(), dtype="f4")
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return tex

    def vao(self, prog: moderngl.Program, attrs: tuple[str, ...]) -> moderngl.VertexArray:
        content = [(self.buffers[a], "3f", a) for a in attrs]
        return self.ctx.vertex_array(prog, content, index_buffer=self.index, index_element_size=4)

    def add_shadeview_glsl(self, scene: shadeview.Scene, shading: str) -> str:
        """shadeview's assembled GLSL for ``shading``, drawn by this bare host loop."""
        key = key_for(scene, shading)
        vs, fs = (assemble(name, key.defines()).text for name in key.files)
        name = f"svglsl_{shading}"
        with self.ctx:
            prog = self.programs[name] = self.ctx.program(vertex_shader=vs, fragment_shader=fs)
            for uname, value in light_uniforms(key, scene, scene.mesh.center, np.asarray(scene.camera.eye)).items():
                prog[uname].write(np.asarray(value, "f4").tobytes())
            self.vaos[name] = self.vao(prog, ("a_pos", "a_normal"))
        self.mvps[name] = view_for(scene, *self.size).mvp.T.astype("f4").tobytes()  # the GLSL flips Y itself
        return name

    def render(self, name: str) -> np.ndarray:
        w, h = self.size
        with self.ctx:
            self.fbo.use()
            self.ctx.enable(moderngl.DEPTH_TEST)
            self.ctx.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            vao = self.vaos[name]
            vao.program["u_mvp"].write(self.mvps.get(name, self.mvp))
            if name == "facefetch":
                self.face_tex.use(0)
            vao.render(moderngl.TRIANGLES)
            out = np.empty((h, w, 3), dtype="f4")
            self.fbo.read_into(out, components=3, dtype="f4")
        return out

    def release(self) -> None:
        with self.ctx:
            for obj in (*self.vaos.values(), *self.programs.values(), *self.buffers.values(),
                        self.index, self.face_tex, *self.fbo.color_attachments, self.fbo.depth_attachment, self.fbo):
                obj.release()


# --- pyrender, in worker processes of its own venv -------------------------------

def pyrender_spec(scenes: dict[str, shadeview.Scene], width: int, height: int, folder: Path) -> Path:
    """The meshes, cameras and lights of ``scenes`` in the worker's format (same data as shadeview's)."""
    meshes = {}
    for key, scene in scenes.items():
        mesh, view = scene.mesh, view_for(scene, width, height)
        npz = folder / f"{key}.npz"
        np.savez(npz, positions=(mesh.positions - mesh.center).astype("f4"),
                 normals=mesh.vertex_normals.astype("f4"), faces=mesh.faces.astype("u4"))
        u = bare_light_values(scene)
        meshes[key] = {"npz": str(npz), "yfov": np.radians(scene.camera.fov), "aspect": width / height,
                       "znear": view.near, "zfar": view.far, "camera_pose": np.linalg.inv(view.view).tolist(),
                       "light_position": u["u_light"].tolist(),
                       # pyrender's point light falls off as 1/d^2: this gives intensity 1 at the centre
                       "light_intensity": float(np.dot(u["u_light"], u["u_light"])),
                       "ambient": u["u_ambient"].tolist()}
    path = folder / "spec.json"
    path.write_text(json.dumps({"width": width, "height": height, "meshes": meshes}))
    return path


class PyrenderWorker:
    def __init__(self, python: str, gl_platform: str, spec: Path):
        env = {**os.environ, "PYOPENGL_PLATFORM": gl_platform}
        self.proc = subprocess.Popen([python, str(HERE / "pyrender_worker.py"), str(spec)], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.info = self._reply()
        self.convert: dict[str, list[float]] = {}  # mesh -> seconds of the float32 conversion

    def _reply(self) -> dict:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"pyrender worker exited with {self.proc.wait()}")
        return json.loads(line)

    def ask(self, **request) -> dict:
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        return self._reply()

    def frame_fn(self, mesh: str) -> Callable[[], float]:
        def run() -> float:
            reply = self.ask(cmd="frame", mesh=mesh)
            self.convert.setdefault(mesh, []).append(reply["convert_s"])
            return reply["render_s"]

        return run

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.write(json.dumps({"cmd": "quit"}) + "\n")
            self.proc.stdin.close()
            self.proc.wait(timeout=30)


def start_pyrender(python: str | None, scenes, width, height, folder: Path) -> dict[str, PyrenderWorker]:
    if not python:
        log("pyrender: skipped (no --pyrender-python)")
        return {}
    spec = pyrender_spec(scenes, width, height, folder)
    workers = {}
    for gl_platform in ("osmesa", "egl"):
        try:
            workers[gl_platform] = PyrenderWorker(python, gl_platform, spec)
            log(f"pyrender {gl_platform}: {workers[gl_platform].info['renderer']}")
        except (OSError, RuntimeError) as exc:
            log(f"pyrender {gl_platform}: skipped ({exc})")
    return workers


# --- the variants of one mesh ---------------------------------------------------

DESCRIPTIONS = {
    "sv_flat": "shadeview flat: per-facet pass (skipped while lights/camera are unchanged), then positions only, "
               "facet colour fetched by gl_PrimitiveID",
    "sv_gouraud": "shadeview Gouraud: illumination per vertex, 1 vec3 varying",
    "sv_phong": "shadeview Phong: illumination per pixel, 2 vec3 varyings",
    "bare_unlit": "bare moderngl, constant colour, positions only (the floor)",
    "bare_gouraud": "bare moderngl, per-vertex Phong illumination, 1 vec3 varying",
    "bare_phong": "bare moderngl, per-pixel Phong illumination, 2 vec3 varyings",
    "pyrender_osmesa": "pyrender 0.1.45, OSMesa, default framebuffer, no MSAA, colour + depth read back (uint8)",
    "pyrender_egl": "pyrender 0.1.45, EGL, its fixed 4x MSAA, blit, colour + depth read back (uint8)",
    "sv_flat_1x1": "shadeview flat into a 1x1 target: vertex work + binning, almost no fragments",
    "sv_gouraud_1x1": "shadeview Gouraud into a 1x1 target",
    "sv_phong_1x1": "shadeview Phong into a 1x1 target",
    "bare_unlit_1x1": "bare unlit into a 1x1 target",
    "bare_gouraud_1x1": "bare Gouraud into a 1x1 target",
    "bare_phong_1x1": "bare Phong into a 1x1 target",
    "bare_primid": "bare unlit whose fragment shader reads gl_PrimitiveID",
    "bare_facefetch": "bare flat.frag equivalent: texelFetch of a facet colour by gl_PrimitiveID",
    "svglsl_gouraud": "shadeview's own Gouraud GLSL drawn by the bare host loop (no Renderer)",
    "svglsl_phong": "shadeview's own Phong GLSL drawn by the bare host loop (no Renderer)",
}


@dataclass
class Setup:
    """Everything one mesh's variants draw with; ``release`` frees the bare GL objects."""

    scene: shadeview.Scene
    scene_1x1: shadeview.Scene
    sv: shadeview.Renderer
    sv_1x1: shadeview.Renderer
    bare: Bare
    bare_1x1: Bare

    def release(self) -> None:
        self.bare.release()
        self.bare_1x1.release()


def make_setup(mesh, args, sv, sv_1x1) -> Setup:
    scene = make_scene(mesh, args.width, args.height)
    scene_1x1 = scene.with_overrides(width=1, height=1)
    setup = Setup(scene, scene_1x1, sv, sv_1x1, Bare(sv.ctx, scene, args.width, args.height),
                  Bare(sv.ctx, scene_1x1, 1, 1))
    for shading in ("gouraud", "phong"):
        setup.bare.add_shadeview_glsl(scene, shading)
    return setup


def variants_for(s: Setup, key: str, workers: dict[str, PyrenderWorker]) -> list[Variant]:
    fns: dict[str, Callable[[], object]] = {}
    for sh in SHADINGS:
        fns[f"sv_{sh}"] = lambda sh=sh: s.sv.render(s.scene, shading=sh)
    for name in ("unlit", "gouraud", "phong"):
        fns[f"bare_{name}"] = lambda name=name: s.bare.render(name)
    out = [Variant(n, n.split("_")[0].replace("sv", "shadeview"), DESCRIPTIONS[n], timed(f)) for n, f in fns.items()]
    for gl_platform, worker in workers.items():
        name = f"pyrender_{gl_platform}"
        out.append(Variant(name, "pyrender", DESCRIPTIONS[name], worker.frame_fn(key)))
    diag: dict[str, Callable[[], object]] = {}
    for sh in SHADINGS:
        diag[f"sv_{sh}_1x1"] = lambda sh=sh: s.sv_1x1.render(s.scene_1x1, shading=sh)
    for name in ("unlit", "gouraud", "phong"):
        diag[f"bare_{name}_1x1"] = lambda name=name: s.bare_1x1.render(name)
    for name in ("primid", "facefetch"):
        diag[f"bare_{name}"] = lambda name=name: s.bare.render(name)
    for sh in ("gouraud", "phong"):
        diag[f"svglsl_{sh}"] = lambda sh=sh: s.bare.render(f"svglsl_{sh}")
    out += [Variant(n, "diagnostic", DESCRIPTIONS[n], timed(f)) for n, f in diag.items()]
    return out


def run_interleaved(variants: list[Variant], warmup: int, frames: int) -> dict[str, list[float]]:
    """Round-robin: one frame of each variant per round, the round's start rotating."""
    times: dict[str, list[float]] = {v.name: [] for v in variants}
    n = len(variants)
    for r in range(warmup + frames):
        for v in variants[r % n:] + variants[: r % n]:
            dt = v.frame()
            if r >= warmup:
                times[v.name].append(dt)
        if r == warmup - 1 or (r >= warmup and (r - warmup + 1) % 10 == 0):
            log(f"  round {r + 1}/{warmup + frames}")
    return times
