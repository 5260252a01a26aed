"""What each skip is worth, measured side by side against its "no skip" twin.

The twins (a generic light loop, flat shading that reads vertex normals,
re-uploading every buffer, drawing back faces) exist only here.
"""

from __future__ import annotations

import math
import sys

import moderngl
import numpy as np

from ..primitives import make_primitive
from ..renderer import Renderer
from ..view import view_for
from ..scene import AmbientLight, DirectionalLight, Material, PointLight, Scene, SpotLight
from ..shaderlib import assemble, shader_dir
from ..variants import key_for, light_uniforms
from .accuracy import scene_for
from .timing import interleaved
from ..vectors import unit as _unit

TYPES = {AmbientLight: 0, DirectionalLight: 1, PointLight: 2, SpotLight: 3}


def _read(name: str) -> str:
    return (shader_dir() / name).read_text()


class GenericPhong:
    """Phong through the run-time light loop of generic.frag, on the renderer's own buffers."""

    def __init__(self, r: Renderer):
        self.r = r
        with r.current():
            vert = assemble("phong.vert", {"FLIP_Y": 1}, read=_read).text
            frag = assemble("generic.frag", read=_read).text
            self.program = r.ctx.program(vertex_shader=vert, fragment_shader=frag)

    def render(self, scene: Scene) -> np.ndarray:
        r, prog = self.r, self.program
        w, h = scene.render.width, scene.render.height
        view = view_for(scene, w, h)
        gpu = r.gpu_mesh(scene.mesh)
        fbo = r.offscreen(w, h)
        with r.current():
            self._uniforms(scene, gpu.origin, view)
            gpu.vao(prog, ("a_pos", "a_normal")).render(moderngl.TRIANGLES)
        return r.read_color(fbo, w, h)

    def _uniforms(self, scene, origin, view) -> None:
        prog, m, lights = self.program, scene.material, scene.lights
        n = len(lights)
        pad = lambda rows, k=3: np.vstack([np.asarray(rows, "f4").reshape(-1, k), np.zeros((8 - n, k), "f4")])
        fields = {
            "u_type": np.array([TYPES[type(l)] for l in lights] + [0] * (8 - n), "i4"),
            "u_pos": pad([np.subtract(getattr(l, "position", origin), origin) for l in lights]),
            "u_dir": pad([_unit(getattr(l, "direction", (0, 0, 1))) for l in lights]),
            "u_I": pad([l.intensity for l in lights]),
            "u_att": pad([getattr(l, "attenuation", (1, 0, 0)) for l in lights]),
            "u_cos_cutoff": pad([math.cos(math.radians(getattr(l, "cutoff", 180))) for l in lights], 1),
            "u_cos_inner": pad([math.cos(math.radians(getattr(l, "inner_deg", 180))) for l in lights], 1),
            "u_exponent": pad([getattr(l, "exponent", 0) for l in lights], 1),
            "u_ka": np.array(m.ka, "f4"), "u_kd": np.array(m.kd, "f4"), "u_ks": np.array(m.ks, "f4"),
            "u_shininess": np.array(m.shininess, "f4"),
            "u_eye": np.subtract(scene.camera.eye, origin).astype("f4"), "u_mvp": view.mvp.T.astype("f4"),
        }
        prog["u_num_lights"].value = n
        for name, value in fields.items():
            if name in prog:  # a light-free scene leaves some unused
                prog[name].write(np.ascontiguousarray(value).tobytes())


def light_scenes(mesh) -> dict[str, Scene]:
    base = scene_for(mesh, 1, 1)
    eight = (
        AmbientLight(0.1), DirectionalLight((1, -1, -1), 0.2), DirectionalLight((-1, -0.5, -1), (0.1, 0.2, 0.3)),
        PointLight((2, 2, 3), 0.4), PointLight((-2, 1, 3), 0.3, attenuation=(1, 0.1, 0.02)),
        PointLight((0, -2, 3), (0.2, 0.1, 0.3)),
        SpotLight((0, 3, 2), (0, -1, -0.6), 0.5, cutoff=30, inner=20, exponent=2),
        SpotLight((3, 0, 2), (-1, 0, -0.6), 0.4, cutoff=25),
    )
    return {
        "one directional": base.replace(lights=(DirectionalLight((-1, -1, -1), 1.0),)),
        "ambient only": base.replace(lights=(AmbientLight(0.8),)),
        "eight mixed": base.replace(lights=eight),
        "ks = 0": base.replace(material=Material(ka=0.2, kd=0.7, ks=0.0, shininess=32.0)),
    }


def run(size, frames: int, levels=(5, 7), backend: str = "auto", log=sys.stderr) -> list[dict]:
    w, h = size
    rows = []
    with Renderer(backend=backend) as r:
        generic = GenericPhong(r)
        for level in levels:
            mesh = make_primitive("icosphere", subdivisions=level)
            for name, scene in light_scenes(mesh).items():
                scene = scene.with_overrides(width=w, height=h)
                spec, gen = r.render(scene, "phong"), generic.render(scene)
                t = interleaved({"specialised": lambda: r.render(scene, "phong"),
                                 "generic": lambda: generic.render(scene)}, frames)
                rows.append(_row(f"light loop: {name}", mesh, size, t["specialised"], t["generic"],
                                 float(np.abs(spec - gen).max())))
            rows.append(_flat_normals(r, mesh, size, frames))
            rows.append(_reupload(r, mesh, size, frames))
            rows.append(_culling(r, mesh, size, frames))
            print(f"bench: skips measured on {mesh.n_faces:,} faces", file=log, flush=True)
    return rows


def _row(name, mesh, size, skip, noskip, max_diff):
    return {"skip": name, "faces": mesh.n_faces, "width": size[0], "height": size[1],
            "with_skip_ms": skip["median_ms"], "without_skip_ms": noskip["median_ms"],
            "ratio": skip["median_ms"] / noskip["median_ms"], "max_pixel_difference": max_diff}


def _flat_normals(r: Renderer, mesh, size, frames):
    """Flat as shipped (positions only) against the same pass reading vertex normals too."""
    scene = scene_for(mesh, *size)
    gpu = r.gpu_mesh(mesh)
    with r.current():
        r.render(scene, "flat")
        key = key_for(scene, "flat")
        defines = key.defines()
        text = assemble("flat.vert", defines).text
        lit = "illuminate(scene_position(a_centroid), a_face_normal);"
        if lit not in text:  # the twin must really read the normals, or it measures nothing
            raise RuntimeError("bench: flat.vert no longer lights the facet as the twin expects")
        text = text.replace("in vec3 a_face_normal;", "in vec3 a_face_normal;\nin vec3 a_normal;\nuniform float u_zero;")
        text = text.replace(lit, lit[:-1] + " + u_zero * a_normal;")
        frag = assemble("flat.frag", defines).text
        prog = r.ctx.program(vertex_shader=text, fragment_shader=frag)
        source = gpu.flat_source
        normals = r.ctx.buffer(mesh.vertex_normals[source].astype("f4").tobytes())
        vao = r.ctx.vertex_array(prog, [(gpu.buffer("flat_positions"), "3f", "a_pos"),
                                        (gpu.buffer("flat_centroids"), "3f", "a_centroid"),
                                        (gpu.buffer("flat_face_normals"), "3f", "a_face_normal"),
                                        (normals, "3f", "a_normal")],
                                 index_buffer=gpu.buffer("flat_indices"), index_element_size=4)
    lights = light_uniforms(key, scene, gpu.origin, np.asarray(scene.camera.eye, dtype=np.float64))
    w, h = size

    def with_normals():
        fbo = r.offscreen(w, h)
        with r.current():
            values = {**lights, "u_mvp": view_for(scene, w, h).mvp.T, "u_zero": np.zeros(())}
            for name, value in values.items():
                prog[name].write(np.ascontiguousarray(value, dtype="f4").tobytes())
            vao.render(moderngl.TRIANGLES)
        return r.read_color(fbo, w, h)

    diff = float(np.abs(with_normals() - r.render(scene, "flat")).max())
    t = interleaved({"skip": lambda: r.render(scene, "flat"), "noskip": with_normals}, frames)
    with r.current():
        for obj in (vao, normals, prog):
            obj.release()
    return _row("flat without vertex normals", mesh, size, t["skip"], t["noskip"], diff)


def _reupload(r: Renderer, mesh, size, frames):
    scene = scene_for(mesh, *size)

    def fresh_upload():
        r.forget_mesh(mesh)
        return r.render(scene, "phong")

    r.render(scene, "phong")
    t = interleaved({"skip": lambda: r.render(scene, "phong"), "noskip": fresh_upload}, frames)
    return _row("re-render without re-upload", mesh, size, t["skip"], t["noskip"], 0.0)


def _culling(r: Renderer, mesh, size, frames):
    """Back-face culling, only ever on a mesh checked closed: the pixels must not change."""
    scene = scene_for(mesh, *size)
    assert mesh.is_closed
    diff = float(np.abs(r.render_frame(scene, "phong", cull=True).color - r.render(scene, "phong")).max())
    t = interleaved({"skip": lambda: r.render_frame(scene, "phong", cull=True),
                     "noskip": lambda: r.render(scene, "phong")}, frames)
    return _row("back-face culling (closed mesh)", mesh, size, t["skip"], t["noskip"], diff)
