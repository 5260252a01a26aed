"""Why a pixel has its value: every term of the formula at one surface point, in all three models. No GL.

The numbers are the float64 host twin (``illumination.py``) evaluated where each
model evaluates the formula: flat at the facet's centroid with its normal,
Gouraud at the facet's three vertices with their normals, then interpolated with
the pixel's barycentric weights, Phong at the point itself with the normal
interpolated and made unit (and bent by a normal map). The surface colour C
(vertex colours interpolated, times the diffuse texel), the emission and the
colour rule are the shaders' (color_frag.glsl): C multiplies the ambient and
diffuse sums, never the specular one. Textures are read with the GL's bilinear
filter at level 0, which is what a magnified picture shows; a minified one's
mipmaps differ a little, and the panel says the texel it used.

The material's illumination model is the host twin's: Blinn–Phong reports H and N·H where Phong reports R
and R·V; glTF's BRDF (``pbr``) reports each light's D, F and Vis, its diffuse (1 − F)·c_diff·Ip·N·L and
specular π·F·D·Vis·Ip·N·L with C inside them (base = base_color·C), and the ambient light's Ia × the
directional albedo; its sums then add up without C: I = E + D + S.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from shadeview.core import srgb
from shadeview.lesson.givens import _plain, _v, input_lines, scene_inputs
from shadeview.lesson.illumination import ambient_term, exposed, light_terms, pbr_ambient, towards_eye
from shadeview.lesson.texels import texel_materials
from shadeview.model.mesh import transformed_tangents
from shadeview.model.scene import AmbientLight, Scene
from shadeview.model.shading_models import LABELS, NAMES
from shadeview.model.surface_point import SurfacePoint, barycentric, occluded
from shadeview.model.texture import alpha_at, sample

SHADOW_RAY_MAX_FACES = 500_000  # past it the panel casts no shadow ray and says so (``traceable``)


@dataclass
class LightReport:
    """One light's terms at the point (Gouraud: its vertices' interpolated, and each vertex's in ``vertices``)."""

    index: int  # in scene.lights
    type: str
    intensity: tuple
    L: np.ndarray | None  # unit towards the light (None for ambient); Gouraud: at the point, for the arrows
    R: np.ndarray | None
    f_att: float = 1.0
    f_spot: float = 1.0
    ndotl: float = 0.0
    rdotv: float = 0.0
    diffuse: np.ndarray = field(default_factory=lambda: np.zeros(3))  # kd·Ip·max(N·L, 0)
    specular: np.ndarray = field(default_factory=lambda: np.zeros(3))  # ks·Ip·max(R·V, 0)^n
    contribution: np.ndarray = field(default_factory=lambda: np.zeros(3))  # f·(C·diffuse + specular), or C·ka·Ia
    vertices: list | None = None  # Gouraud: the same terms at each of the three corners
    visible: float = 1.0  # 1 where the light reaches the point, 0 in its cast shadow (Gouraud: weighed)
    d: float | None = None  # the distance from the point to the light (None: directional, ambient)
    cos_gamma: float | None = None  # a spot's: the angle between its axis and the way to the point
    interpolated: bool = False  # Gouraud: every number above weighed from the three corners' (``vertices``)
    # glTF's BRDF (pbr): Trowbridge–Reitz D, Schlick's F (RGB), the Smith visibility Vis; None otherwise.
    # Blinn–Phong: R holds H and rdotv N·H.
    D: float | None = None
    F: np.ndarray | None = None
    Vis: float | None = None


@dataclass
class ModelReport:
    shading: str
    position: np.ndarray  # where the formula was evaluated (Gouraud: the three corners)
    normal: np.ndarray  # the shading normal (Gouraud: the three vertex normals), two-sided sign applied
    view: np.ndarray  # V at the position(s)
    lights: list[LightReport]
    ambient: np.ndarray  # ka·ΣIa
    color: np.ndarray | None  # C, where the object has vertex colours or a texture
    emission: np.ndarray
    diffuse_sum: np.ndarray  # D: ambient + Σ f·diffuse, which C multiplies
    specular_sum: np.ndarray  # S: Σ f·specular
    unclamped: np.ndarray  # E + C·D + S (unlit: E + C·kd)
    clamped: np.ndarray
    output: np.ndarray  # the clamped value as the frame holds it: sRGB-encoded where the scene asks

    @property
    def byte(self) -> np.ndarray:
        return self.output * 255.0


@dataclass
class Explanation:
    """The panel of one pixel: the surface point, and each model's terms there."""

    point: SurfacePoint
    object_name: str
    shading: str  # the model shown; all three are in ``models``
    models: dict[str, ModelReport]
    srgb: bool
    unlit: bool
    notes: list[str]
    normal_mapped: bool = False  # Phong's normal is the normal map's (flat and Gouraud keep their own)
    inputs: dict = field(default_factory=dict)  # what the formula is given: ``scene_inputs``

    @property
    def shown(self) -> ModelReport:
        return self.models[self.shading]

    def differences(self) -> dict[str, np.ndarray]:
        """Each model's output minus the shown model's, in /255."""
        ref = self.shown.byte
        return {name: m.byte - ref for name, m in self.models.items()}

    def to_dict(self) -> dict:
        return _plain({
            "pixel": list(self.point.pixel), "face": self.point.face, "object": self.point.object_index,
            "object_name": self.object_name, "instance": self.point.instance, "facet": self.point.facet,
            "barycentric": self.point.barycentric, "point": self.point.point, "shading": self.shading,
            "srgb_output": self.srgb, "unlit": self.unlit, "normal_mapped": self.normal_mapped, "notes": self.notes,
            "inputs": self.inputs,
            "models": {name: _model_dict(m) for name, m in self.models.items()},
        })


def explain(scene: Scene, point: SurfacePoint, shading: str | None = None, sampled: dict | None = None) -> Explanation:
    """Every term at ``point`` in the three models; ``shading`` (default the scene's) is the one shown.

    ``sampled`` (``Renderer.sampled_inputs``): what the object's pictures gave the GPU's fragment at this pixel,
    filtered as the GL filters them (mipmaps, anisotropy): then C, E and the normal map's normal are those,
    and the formula is the host's; without it they are read on the host, bilinearly at level 0."""
    shading = shading or scene.render.shading
    obj = scene.objects[point.object_index]
    material = scene.material_of(obj)
    two_sided = scene.render.two_sided if material.double_sided is None else material.double_sided
    sign = -1.0 if (two_sided and point.back) else 1.0
    if sampled is not None:
        notes = ["the pictures' values as the GPU filtered them at this pixel"]
        color = sampled["color"] if (obj.mesh.colors is not None or obj.texture is not None) else None
        emission = sampled["emission"] if obj.emission_map is not None else np.asarray(material.ke, dtype=np.float64)
    else:
        color, notes = _surface_color(scene, obj, point)
        emission = _emission(scene, obj, point, material)
    ambient = ambient_term(material, scene.lights)
    eye = np.asarray(scene.camera.eye, dtype=np.float64)
    b = point.barycentric
    texels = texel_materials(obj, point, material)
    if texels is not None:
        notes.append(texels[shading][1])
    models = {}
    for name in NAMES:
        if name == "flat":
            P = point.corners.mean(axis=0)
            N = sign * point.face_normal
        elif name == "gouraud":
            P, N = point.corners, sign * point.vertex_normals
        else:
            P = point.point
            N = b @ point.vertex_normals
            N = N / max(float(np.linalg.norm(N)), 1e-300)
            if obj.normal_map is not None and sampled is not None:
                bent = np.asarray(sampled["normal"], dtype=np.float64)
                N = bent / max(float(np.linalg.norm(bent)), 1e-300)
            elif obj.normal_map is not None:
                N = _bent(obj, point, N)
            N = sign * N
        at = material if texels is None else texels[name][0]
        models[name] = _model(name, scene, at, P, N, eye, b, ambient, color, emission)
    if obj.normal_map is not None:
        notes.append("Phong's normal is bent by the normal map; flat and Gouraud keep their own")
    if any(getattr(light, "shadows", False) for light in scene.lights) and not traceable(scene):
        notes.append(f"cast shadows not traced: more than {SHADOW_RAY_MAX_FACES:,} faces; the terms are the lit ones")
    if material.alpha_mode == "blend":
        notes.append(f"blended (opacity {material.alpha:g}): the pixel mixes this surface with what lies behind it")
    return Explanation(point, obj.name, shading, models, scene.srgb, material.unlit, notes, obj.normal_map is not None,
                       scene_inputs(scene, material, color, emission))


def _model(name, scene, material, P, N, eye, b, ambient, color, emission) -> ModelReport:
    gouraud = name == "gouraud"
    V = towards_eye(P, eye)
    surface = np.ones(3) if color is None else color
    lights: list[LightReport] = []
    pbr = material.illumination == "pbr" and not material.unlit
    # C multiplies D in the classic models; under pbr the surface colour is inside every term (base_color·C)
    C = np.ones(3) if pbr else surface
    if pbr:  # the ambient term depends on N·V
        amb_d, amb_s = pbr_ambient(material, scene.lights, np.asarray(N, dtype=np.float64), V, surface)
        occlusion = np.asarray(getattr(material, "occlusion", 1.0), dtype=np.float64)
        occlusion = occlusion[..., None] if occlusion.ndim else occlusion  # dims the ambient term alone
        amb_d, amb_s = amb_d * occlusion, amb_s * occlusion
        if gouraud:
            amb_d, amb_s = b @ amb_d, b @ amb_s
        ambient = amb_d + amb_s
        total = sum((np.asarray(l.intensity, dtype=np.float64) for l in scene.lights if isinstance(l, AmbientLight)),
                    np.zeros(3))
    if material.unlit:
        D, S = np.asarray(material.kd, dtype=np.float64), np.zeros(3)
        unclamped = emission + C * D
    else:
        # glTF's occlusion picture dims ka·Ia alone (texels.py); Gouraud's corners' values weighed at the pixel
        occlusion = np.asarray(getattr(material, "occlusion", 1.0), dtype=np.float64)
        occlusion = float(b @ occlusion) if occlusion.ndim else float(occlusion)
        if not pbr:
            ambient = ambient * occlusion
        D, S = (amb_d.copy(), amb_s.copy()) if pbr else (ambient.copy(), np.zeros(3))
        for i, light in enumerate(scene.lights):
            if isinstance(light, AmbientLight):
                share = (ambient * np.asarray(light.intensity) / np.where(total > 0, total, 1.0) if pbr
                         else C * np.asarray(material.ka) * np.asarray(light.intensity) * occlusion)
                lights.append(LightReport(i, "ambient", tuple(light.intensity), None, None, contribution=share))
                continue
            t = light_terms(light, P, N, V, material, surface if pbr else None)
            if getattr(light, "shadows", False) and traceable(scene):  # a hidden point loses this light's terms
                t = _shadowed(scene, light, P, t)
            if gouraud:  # each term at the corners, then the pixel's weights of them, as the varyings are
                at = [_report(i, light, t, k, C, P) for k in range(3)]
                report = _report_weighted(i, light, at, b)
                D, S = D + _weighted(at, b, "fd"), S + _weighted(at, b, "fs")
            else:
                report = _report(i, light, t, None, C, P)
                f = report.visible * report.f_att * report.f_spot
                D, S = D + f * report.diffuse, S + f * report.specular
            lights.append(report)
        unclamped = emission + C * D + S
    clamped = np.clip(exposed(unclamped, scene.render), 0.0, 1.0)  # render.exposure and tone_map, where set
    output = srgb.encode(clamped) if scene.srgb else clamped
    pos = P if gouraud else np.asarray(P, dtype=np.float64)
    return ModelReport(name, pos, N, V, lights, ambient, color, emission, D, S, unclamped, clamped, output)


def traceable(scene: Scene) -> bool:
    """Whether the panel's shadow rays may be cast: a few rays of numpy over every face cost about 0.1 s per
    million faces, which a pick must not pay on a huge scan (the render thread serves every tab)."""
    return scene.n_faces <= SHADOW_RAY_MAX_FACES


def _shadowed(scene: Scene, light, P, t):
    """The light's terms with its visibility, 0 or 1, by a shadow ray from each point on the host (the shadow map
    the GPU reads may differ within a texel of a shadow's edge)."""
    mesh = scene.merged_mesh
    points = np.atleast_2d(P)
    L = np.atleast_2d(t.L)
    lit = np.atleast_1d(t.ndotl) > 0.0
    far = (np.full(len(points), np.inf) if light.type == "directional"
           else np.linalg.norm(np.asarray(light.position, dtype=np.float64) - points, axis=1))
    hole = _holes(scene)
    seen = np.array([not (lit[k] and occluded(mesh.positions, mesh.faces, points[k], L[k], far[k], hole))
                     for k in range(len(points))], dtype=np.float64)
    return t._replace(visible=seen if np.ndim(P) > 1 else seen[0])


def _holes(scene: Scene):
    """The shadow rays' ``hole`` (surface_point.occluded) for a scene with masks: whether a face of the merged
    mesh is met, at a point, where its mask's opacity is below the cut-off (the texture read as the GL's
    LINEAR filter on level 0; the shadow pass may read a coarser level of a minified picture). None without."""
    masks, start = [], 0
    for obj in scene.objects:
        n = obj.world_mesh.n_faces
        if scene.material_of(obj).alpha_mode == "mask":
            masks.append((start, start + n, obj))
        start += n
    if not masks:
        return None

    def hole(face: int, point: np.ndarray) -> bool:
        owner = next((m for m in masks if m[0] <= face < m[1]), None)
        if owner is None:
            return False
        obj, material = owner[2], scene.material_of(owner[2])
        opacity = float(material.alpha)
        texture = obj.texture
        if texture is not None and texture.alpha is not None:
            mesh = obj.world_mesh
            vertices = mesh.faces[face - owner[0]]
            uvs = mesh.uvs2 if texture.uv_set == 1 else mesh.uvs
            uv = barycentric(mesh.positions[vertices].astype(np.float64), point) @ uvs[vertices]
            opacity *= float(alpha_at(texture, uv, srgb=scene.srgb))
        return opacity < float(material.alpha_cutoff)

    return hole


def _report(i, light, t, k, C, P) -> LightReport:
    pick = (lambda a: a) if k is None else (lambda a: a[k])
    f_att, f_spot = float(pick(t.f_att)), float(pick(t.f_spot))
    visible = float(t.visible if np.ndim(t.visible) == 0 else pick(t.visible))
    diffuse, specular = pick(t.diffuse), pick(t.specular)
    d, cos_g = _geometry(light, np.asarray(pick(P), dtype=np.float64), pick(t.L))
    brdf = {} if t.D is None else {"D": float(pick(t.D)), "F": pick(t.F), "Vis": float(pick(t.Vis))}
    return LightReport(i, light.type, tuple(light.intensity), pick(t.L), pick(t.R), f_att, f_spot,
                       float(pick(t.ndotl)), float(pick(t.rdotv)), diffuse, specular,
                       visible * f_att * f_spot * (C * diffuse + specular), visible=visible, d=d, cos_gamma=cos_g,
                       **brdf)


def _geometry(light, P, L):
    """d, the distance from the point P to the light, and a spot's cos γ = −L·axis."""
    cos_g = None
    if light.type == "spot":
        axis = np.asarray(light.direction, dtype=np.float64)
        cos_g = float(-np.dot(L, axis / np.linalg.norm(axis)))
    d = None if light.type == "directional" else float(
        np.linalg.norm(np.asarray(light.position, dtype=np.float64) - P))
    return d, cos_g


def _weighted(at: list[LightReport], b: np.ndarray, what: str) -> np.ndarray:
    """The pixel's weights of a corner term: f·diffuse ("fd") or f·specular ("fs")."""
    return sum(w * r.visible * r.f_att * r.f_spot * (r.diffuse if what == "fd" else r.specular) for w, r in zip(b, at))


def _report_weighted(i, light, at: list[LightReport], b) -> LightReport:
    """Gouraud's light at the pixel: every scalar and term its corners' weighed by the pixel's barycentric
    weights (the sums weigh the products f·diffuse and f·specular, as the varyings carry them)."""
    mix = lambda name: sum(w * getattr(r, name) for w, r in zip(b, at))  # noqa: E731
    report = LightReport(i, light.type, tuple(light.intensity), mix("L"), mix("R"), float(mix("f_att")),
                       float(mix("f_spot")), float(mix("ndotl")), float(mix("rdotv")), mix("diffuse"), mix("specular"),
                       mix("contribution"), vertices=at, visible=float(mix("visible")),
                       d=None if at[0].d is None else float(mix("d")),
                       cos_gamma=None if at[0].cos_gamma is None else float(mix("cos_gamma")), interpolated=True)
    if at[0].D is not None:  # glTF's BRDF's factors, weighed like the rest
        report.D, report.F, report.Vis = float(mix("D")), mix("F"), float(mix("Vis"))
    return report



def _surface_color(scene: Scene, obj, point: SurfacePoint) -> tuple[np.ndarray | None, list[str]]:
    """C at the point: the vertex colours weighed (decoded first where the scene manages colour and they are
    sRGB-coded), times the diffuse texel at the set its picture reads."""
    mesh, b, notes = obj.mesh, point.barycentric, []
    if mesh.colors is None and obj.texture is None:
        return None, notes
    C = np.ones(3)
    if mesh.colors is not None:
        colors = mesh.colors[point.vertices].astype(np.float64)
        if scene.srgb and mesh.color_space == "srgb":
            colors = srgb.decode(colors)
        C = C * (b @ colors)
    if obj.texture is not None:
        uvs = mesh.uvs2 if obj.texture.uv_set == 1 else mesh.uvs
        uv = b @ uvs[point.vertices].astype(np.float64)
        C = C * sample(obj.texture, uv, decode=scene.srgb)
        notes.append(f"texel at uv ({uv[0]:.4f}, {uv[1]:.4f}), bilinear at level 0")
    return C, notes


def _emission(scene: Scene, obj, point: SurfacePoint, material) -> np.ndarray:
    ke = np.asarray(material.ke, dtype=np.float64)
    if obj.emission_map is None or not ke.any():
        return ke
    mesh = obj.mesh
    uvs = mesh.uvs2 if obj.emission_map.uv_set == 1 else mesh.uvs
    uv = point.barycentric @ uvs[point.vertices].astype(np.float64)
    return ke * sample(obj.emission_map, uv, decode=scene.srgb)


def _bent(obj, point: SurfacePoint, N: np.ndarray) -> np.ndarray:
    """normal_map_frag.glsl on the host: T interpolated and made orthogonal to N, B = w·(N × T), the map's
    n = 2·texel − 1 (as stored) with n.xy scaled."""
    tangents = obj.mesh.tangents[point.vertices].astype(np.float64)
    if obj.instances is not None:
        tangents = transformed_tangents(tangents, obj.instances[point.instance][:3, :3])
    t = point.barycentric @ tangents
    T = t[:3] - N * float(np.dot(N, t[:3]))
    length = float(np.linalg.norm(T))
    if length <= 0.0:
        return N
    T = T / length
    B = np.cross(N, T) * (-1.0 if t[3] < 0.0 else 1.0)
    uv = point.barycentric @ obj.mesh.uvs[point.vertices].astype(np.float64)
    n = sample(obj.normal_map, uv, decode=False) * 2.0 - 1.0
    n[:2] *= obj.normal_scale
    bent = T * n[0] + B * n[1] + N * n[2]
    return bent / max(float(np.linalg.norm(bent)), 1e-300)


def _model_dict(m: ModelReport) -> dict:
    return {
        "label": LABELS[m.shading], "position": m.position, "normal": m.normal, "view": m.view,
        "ambient": m.ambient, "color": m.color, "emission": m.emission, "diffuse_sum": m.diffuse_sum,
        "specular_sum": m.specular_sum, "unclamped": m.unclamped, "clamped": m.clamped, "output": m.output,
        "output_255": m.byte,
        "lights": [{k: v for k, v in vars(r).items() if k != "vertices"} |
                   ({"vertices": [{k: v for k, v in vars(c).items() if k != "vertices"} for c in r.vertices]}
                    if r.vertices else {}) for r in m.lights],
    }


BLANK = "______"  # a computed value left for the student (--worksheet)


def _light_line(r: LightReport, gouraud: bool, blank: bool = False, blinn: bool = False) -> str:
    c = (lambda text: BLANK) if blank else (lambda text: text)  # noqa: E731
    if r.type == "ambient":
        return f"  {r.index} ambient      Ia {_v(r.intensity, 3)}  → C·ka·Ia {c(_v(r.contribution))}"
    geo = (f"  d {c(f'{r.d:.4f}')}" if r.d is not None else "") + (
        f"  cos γ {c(f'{r.cos_gamma:+.4f}')}" if r.cos_gamma is not None else "")
    cone = f"  f_spot {c(f'{r.f_spot:.4f}')}" if r.type == "spot" else ""
    att = f"  f_att {c(f'{r.f_att:.4f}')}" if r.type != "directional" else ""
    if r.D is not None:  # glTF's BRDF
        lobes = (f"D {c(f'{r.D:.4f}')}  F {c(_v(r.F))}  Vis {c(f'{r.Vis:.4f}')}  N·H {c(f'{r.rdotv:+.4f}')}  "
                 f"(1−F)·c_diff·Ip·N·L {c(_v(r.diffuse))}  π·F·D·Vis·Ip·N·L {c(_v(r.specular))}")
    elif blinn:
        lobes = (f"kd·Ip·max(N·L,0) {c(_v(r.diffuse))}  N·H {c(f'{r.rdotv:+.4f}')}  ks·Ip·max(N·H,0)^n "
                 f"{c(_v(r.specular))}")
    else:
        lobes = (f"kd·Ip·max(N·L,0) {c(_v(r.diffuse))}  R·V {c(f'{r.rdotv:+.4f}')}  ks·Ip·max(R·V,0)^n "
                 f"{c(_v(r.specular))}")
    return (f"  {r.index} {r.type:<12} Ip {_v(r.intensity, 3)}{geo}{att}{cone}  N·L {c(f'{r.ndotl:+.4f}')}  "
            f"{lobes}  → {c(_v(r.contribution))}"
            + ("" if r.visible == 1.0 else f"  in its shadow (visible {r.visible:g})")
            + ("  (interpolated from the corners)" if gouraud else ""))


def _corner_lines(r: LightReport, half: bool = False) -> list[str]:
    """Gouraud: the three corners' values of a light's averaged quantities, which the pixel weighs."""
    out = []
    for k, v in enumerate(r.vertices or []):
        geo = (f"  d {v.d:.4f}" if v.d is not None else "") + (
            f"  cos γ {v.cos_gamma:+.4f}" if v.cos_gamma is not None else "")
        r_, rv = ("H", "N·H") if half else ("R", "R·V")  # Blinn–Phong's and glTF's BRDF's half vector
        out.append(f"      corner {k}: L {_v(v.L)}  {r_} {_v(v.R)}{geo}  f_att {v.f_att:.4f}  f_spot {v.f_spot:.4f}  "
                   f"N·L {v.ndotl:+.4f}  {rv} {v.rdotv:+.4f}")
    return out


def lines(e: Explanation, blank: bool = False) -> list[str]:
    """The panel as text lines: the inputs, the point, the shown model's every term, then all three models'
    values. ``blank``: every computed value left as a blank to fill (an exercise sheet; ``answer_key``)."""
    p, m = e.point, e.shown
    gouraud = m.shading == "gouraud"
    head = [f"pixel ({p.pixel[0]}, {p.pixel[1]})  object {p.object_index}" + (f" {e.object_name!r}" if e.object_name else "")
            + (f"  instance {p.instance}" if p.instance else "") + f"  facet {p.facet}"] + input_lines(e) + [
            f"point {_v(p.point)}  barycentric {_v(p.barycentric)}" + ("  (its back face)" if p.back else ""),
            f"{LABELS[m.shading]}: " + {
                "flat": f"at the centroid {_v(m.position)}, the facet's normal N {_v(m.normal)}",
                "gouraud": "at the three corners, with their normals, then weighed by the barycentric coordinates",
                "phong": "at the point, N interpolated and made unit"
                         + (", then bent by the normal map" if e.normal_mapped else "") + f" {_v(m.normal)}"}[m.shading]]
    if gouraud:
        head += [f"  corner {k}: P {_v(pos)}  N {_v(n)}" for k, (pos, n) in enumerate(zip(m.position, m.normal))]
    body = [f"  V {_v(m.view if not gouraud else p.barycentric @ m.view)}" + ("  (interpolated from the corners)"
                                                                            if gouraud else "")]
    if e.unlit:
        body.append("  unlit: I = E + C·kd, no light")
    for r in m.lights:
        body.append(_light_line(r, gouraud, blank, e.inputs.get("material", {}).get("illumination") == "blinn"))
        if gouraud and not blank:
            body += _corner_lines(r, e.inputs.get("material", {}).get("illumination") in ("blinn", "pbr"))
    c = (lambda text: BLANK) if blank else (lambda text: text)  # noqa: E731
    pbr = e.inputs.get("material", {}).get("illumination") == "pbr" and not e.unlit
    body.append(f"  ambient ΣIa·albedo(N·V) {c(_v(m.ambient))}" if pbr else f"  ambient ka·ΣIa {c(_v(m.ambient))}")
    if m.color is not None:
        body.append(f"  surface colour C {_v(m.color)}")
    if np.any(m.emission):
        body.append(f"  emission E {_v(m.emission)}")
    body.append(f"  sum {'E + D + S (C inside)' if pbr else 'E + C·D + S'} {c(_v(m.unclamped))}  clamped {c(_v(m.clamped))}"
                + ("  sRGB-encoded " + c(_v(m.output)) if e.srgb else "") + f"  = {c(_v(m.byte, 2))} /255")
    if blank:
        return head + body
    diff = e.differences()
    models = ["the three models at this pixel (/255, and minus the shown one's):"] + [
        f"  {LABELS[name]:<8} {_v(r.byte, 2)}  Δ {_v(diff[name], 2)}" for name, r in e.models.items()]
    return head + body + models + [f"note: {n}" for n in e.notes]


def answer_key(e: Explanation) -> list[str]:
    """The worksheet's answers: the shown model's values, light by light, then the pixel."""
    m, gouraud = e.shown, e.shown.shading == "gouraud"
    out = []
    for r in m.lights:
        out.append(_light_line(r, gouraud, blinn=e.inputs.get("material", {}).get("illumination") == "blinn"))
        if gouraud:
            out += _corner_lines(r, e.inputs.get("material", {}).get("illumination") in ("blinn", "pbr"))
    return out + [f"  ambient ka·ΣIa {_v(m.ambient)}", f"  sum {_v(m.unclamped)}  clamped {_v(m.clamped)}  = "
                  f"{_v(m.byte, 2)} /255"]
