"""Scene description: objects (meshes with their materials), lights, camera and render settings.

``Scene.load`` reads TOML or JSON (the same keys), validates every value with
its key path in the error, and loads the meshes. ``Scene.from_mesh`` gives the
documented default scene for a bare mesh. Pure Python and numpy; no GL.
"""

from __future__ import annotations

import dataclasses
import json
import os
import tomllib
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from . import schema as S
from .camera import frame_sphere
from .errors import MeshError, SceneError
from .mesh import NORMAL_MODES, Mesh, Part, load_parts, merge_meshes
from .primitives import MIN_INT, PARAMETERS, make_primitive
from .texture import Texture
from .vectors import unit, usable

SHADINGS = ("flat", "gouraud", "phong")
LIGHT_TYPES = ("ambient", "directional", "point", "spot")
MAX_SIZE = 65536  # a sanity bound; the renderer checks the context's own, smaller limit

RGB = tuple[float, float, float]


@dataclass(frozen=True)
class Material:
    ka: RGB = (0.2, 0.2, 0.2)
    kd: RGB = (0.6, 0.6, 0.6)
    ks: RGB = (0.3, 0.3, 0.3)
    shininess: float = 32.0


@dataclass(frozen=True)
class AmbientLight:
    intensity: RGB = (0.3, 0.3, 0.3)
    type: str = field(default="ambient", init=False)


@dataclass(frozen=True)
class DirectionalLight:
    direction: tuple[float, float, float] = (-1.0, -1.0, -1.0)  # the way the light travels
    intensity: RGB = (1.0, 1.0, 1.0)
    type: str = field(default="directional", init=False)


@dataclass(frozen=True)
class PointLight:
    position: tuple[float, float, float] = (3.0, 3.0, 5.0)
    intensity: RGB = (1.0, 1.0, 1.0)
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)  # f_att = 1/(c + l d + q d²)
    type: str = field(default="point", init=False)


@dataclass(frozen=True)
class SpotLight:
    position: tuple[float, float, float] = (0.0, 4.0, 0.0)
    direction: tuple[float, float, float] = (0.0, -1.0, 0.0)
    intensity: RGB = (1.0, 1.0, 1.0)
    cutoff: float = 30.0  # half-angle of the cone, degrees
    inner: float | None = None  # None: equal to cutoff, a hard edge
    exponent: float = 0.0
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)
    type: str = field(default="spot", init=False)

    @property
    def inner_deg(self) -> float:
        return self.cutoff if self.inner is None else self.inner


Light = AmbientLight | DirectionalLight | PointLight | SpotLight


@dataclass(frozen=True)
class Camera:
    eye: tuple[float, float, float] = (0.0, 0.0, 4.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = 45.0  # vertical, degrees
    near: float | None = None  # None: fitted to the mesh's bounds
    far: float | None = None
    # True for the default camera: the eye's distance is re-fitted for each frame's
    # aspect, so a narrow panel or a --size override still shows the whole mesh.
    framing: bool = False


@dataclass(frozen=True)
class RenderSettings:
    shading: str = "phong"
    width: int = 512
    height: int = 512
    background: RGB = (0.0, 0.0, 0.0)
    srgb: bool = False
    two_sided: bool = True  # a back face is lit with its normal negated, not left dark


@dataclass(frozen=True, eq=False)
class Object:
    """One mesh of a scene, in world coordinates, with its own material (None: the
    scene's) and optionally a diffuse texture, which needs the mesh's ``uvs``."""

    mesh: Mesh
    material: Material | None = None
    name: str = ""
    texture: Texture | None = None


class Bounds(NamedTuple):
    """A bounding sphere: what framing, near/far fitting and culling need of a mesh or a scene."""

    center: np.ndarray
    radius: float


@dataclass(frozen=True, eq=False)
class Scene:
    """A scene of one mesh (``mesh``) or several objects (``objects``).

    A one-object scene has both: ``mesh`` is its mesh. A scene of several has
    ``mesh = None``. ``material`` is the default of every object without one.
    """

    mesh: Mesh | None = None
    material: Material = Material()
    lights: tuple[Light, ...] = ()
    camera: Camera = Camera()
    render: RenderSettings = RenderSettings()
    source: str = "<scene>"
    objects: tuple[Object, ...] = ()

    def replace(self, **changes) -> "Scene":
        """A copy with ``changes``; a new ``mesh`` replaces the single object's mesh, new ``objects`` the mesh."""
        if "mesh" in changes and "objects" not in changes:
            if len(self.objects) > 1:
                raise SceneError(f"{self.source}: the scene has {len(self.objects)} objects; replace objects, not mesh")
            keep = self.objects[0] if self.objects else Object(changes["mesh"])
            changes["objects"] = (dataclasses.replace(keep, mesh=changes["mesh"]),)
        elif "objects" in changes and "mesh" not in changes:
            changes["mesh"] = None
        return dataclasses.replace(self, **changes)

    def __post_init__(self):
        # Scenes built in Python get the same checks as scene files, where they enter.
        objects = self.objects or ((Object(self.mesh),) if self.mesh is not None else ())
        if not objects:
            raise SceneError(f"{self.source}: a scene needs a mesh or at least one object")
        checked = []
        for i, obj in enumerate(objects):
            where = "mesh" if not self.objects else f"objects[{i}]"
            if not isinstance(obj, Object):
                raise SceneError(f"{self.source}: {where}: expected a shadeview Object, got {type(obj).__name__}")
            if not isinstance(obj.mesh, Mesh):
                raise SceneError(f"{self.source}: {where}: expected a shadeview Mesh, got {type(obj.mesh).__name__}")
            if obj.texture is not None and not isinstance(obj.texture, Texture):
                raise SceneError(f"{self.source}: {where}: texture: expected a shadeview Texture")
            if obj.texture is not None and obj.mesh.uvs is None:
                raise SceneError(f"{self.source}: {where}: a texture needs texture coordinates, and the mesh has none")
            if obj.material is not None:
                try:
                    obj = dataclasses.replace(obj, material=Material(
                        **S.check_table(dataclasses.asdict(obj.material), _MATERIAL, f"{where}.material")))
                except S.Invalid as exc:
                    raise S.scene_error(self.source, exc) from None
            checked.append(obj)
        if self.mesh is not None and (len(checked) != 1 or checked[0].mesh is not self.mesh):
            raise SceneError(f"{self.source}: give mesh or objects, not both")
        object.__setattr__(self, "objects", tuple(checked))
        object.__setattr__(self, "mesh", checked[0].mesh if len(checked) == 1 else None)
        try:
            material = Material(**S.check_table(dataclasses.asdict(self.material), _MATERIAL, "material"))
            render = RenderSettings(**S.check_table(dataclasses.asdict(self.render), _RENDER, "render"))
            cam = {k: v for k, v in dataclasses.asdict(self.camera).items() if v is not None and k != "framing"}
            camera = Camera(**S.check_table(cam, _CAMERA, "camera"), framing=self.camera.framing)
            check_camera(camera)
        except S.Invalid as exc:
            raise S.scene_error(self.source, exc) from None
        object.__setattr__(self, "material", material)
        object.__setattr__(self, "render", render)
        object.__setattr__(self, "camera", camera)
        object.__setattr__(self, "lights", validate_lights(self.lights, self.source))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Scene":
        """Read a ``.toml`` or ``.json`` scene file, or a bare mesh file."""
        src = os.fspath(path)
        suffix = os.path.splitext(src)[1].lower()
        if suffix not in (".toml", ".json"):
            return cls.from_mesh(src)
        data = _read_document(src, suffix)
        try:
            return _build(data, src)
        except S.Invalid as exc:
            raise S.scene_error(src, exc) from None

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>", base_dir: str = ".") -> "Scene":
        try:
            return _build(data, source, base_dir)
        except S.Invalid as exc:
            raise S.scene_error(source, exc) from None

    @classmethod
    def from_mesh(cls, mesh: Mesh | str | os.PathLike, normals: str = "auto", crease="auto",
                  **overrides) -> "Scene":
        """The default scene: framing camera, default material, ambient + a point light by the eye.

        A file of several geometries, or with its own materials, colours or
        textures, gives one object per geometry with what the file says."""
        if isinstance(mesh, Mesh):
            objects = (Object(mesh),)
        else:
            objects = objects_from_parts(load_parts(mesh, normals=normals, crease=crease), {})
        bounds = bounds_of(objects)
        render = overrides.pop("render", RenderSettings())
        camera = overrides.pop("camera", None) or default_camera(bounds, render)
        lights = overrides.pop("lights", None)
        if lights is None:
            lights = default_lights(bounds, camera)
        return cls(objects=objects, camera=camera, lights=tuple(lights), render=render,
                   source=objects[0].mesh.source, **overrides)

    def material_of(self, obj: Object) -> Material:
        return obj.material if obj.material is not None else self.material

    @cached_property
    def bounds(self) -> Bounds:
        """The bounding sphere of every object: the one mesh's own for a one-object scene."""
        return bounds_of(self.objects)

    @property
    def n_faces(self) -> int:
        return sum(o.mesh.n_faces for o in self.objects)

    @cached_property
    def merged_mesh(self) -> Mesh:
        """Every object's mesh as one (the mesh itself for one object): for overlays, picking and
        counts, which see the scene as one surface; drawing keeps the objects apart."""
        return merge_meshes([o.mesh for o in self.objects], self.source)

    def with_overrides(self, *, shading=None, width=None, height=None) -> "Scene":
        r = self.render
        r = dataclasses.replace(
            r,
            shading=shading or r.shading,
            width=width or r.width,
            height=height or r.height,
        )
        return dataclasses.replace(self, render=r)


DEFAULT_VIEW = (0.35, 0.25, 1.0)  # a three-quarter view from +Z, slightly right and above


def objects_from_parts(parts, top: dict, table: dict | None = None, name: str = "") -> tuple[Object, ...]:
    """Objects of a file's parts. Material, key by key: the scene's object ``table``,
    else the file, else ``top`` (the keys the scene's [material] sets), else the defaults."""
    out = []
    for part in parts:
        keys = {**top, **(part.material or {}), **(table or {})}
        material = Material(**{**dataclasses.asdict(Material()), **keys}) if (part.material or table) else None
        label = name if len(parts) == 1 else (f"{name}/{part.name}" if name else part.name)
        out.append(Object(part.mesh, material, label or (name if len(parts) == 1 else ""), part.texture))
    return tuple(out)


class LightsByType(NamedTuple):
    """A scene's lights sorted by type, in their order: the one place that does it (the variant
    key, the uniforms, the viewer's selection and the command line all read this)."""

    ambient: tuple
    directional: tuple
    point: tuple
    spot: tuple

    @property
    def direct(self) -> tuple:
        """The lights that have a direction at a point, in the order the shaders loop over them."""
        return self.directional + self.point + self.spot


def lights_by_type(lights) -> LightsByType:
    return LightsByType(*(tuple(light for light in lights if light.type == kind) for kind in LIGHT_TYPES))


def bounds_of(objects) -> Bounds:
    """The bounding sphere of the objects: the one mesh's own for a single object."""
    if len(objects) == 1:
        m = objects[0].mesh
        return Bounds(m.center, m.radius)
    return merged_bounds([o.mesh for o in objects])


def merged_bounds(meshes) -> Bounds:
    """A sphere around the meshes' bounding spheres, centred on their joint bounding box."""
    lo = np.min([m.bounds[0] for m in meshes], axis=0)
    hi = np.max([m.bounds[1] for m in meshes], axis=0)
    center = (lo + hi) / 2
    radius = max(float(np.linalg.norm(m.center - center)) + m.radius for m in meshes)
    return Bounds(center, radius)


def default_camera(mesh, render: RenderSettings = RenderSettings(), fov: float = 45.0) -> Camera:
    """A camera that frames the bounding sphere of ``mesh`` (a Mesh or Bounds) from ``DEFAULT_VIEW``."""
    eye = frame_sphere(mesh.center, mesh.radius, fov, render.width / render.height, DEFAULT_VIEW)
    return Camera(eye=tuple(eye), target=tuple(mesh.center), up=(0.0, 1.0, 0.0), fov=fov, framing=True)


def default_lights(mesh, camera: Camera) -> tuple[Light, ...]:
    """Ambient plus a white point light above and to the right of the eye (``mesh``: a Mesh or Bounds)."""
    eye = np.asarray(camera.eye)
    offset = np.array([0.5, 0.5, 0.0]) * mesh.radius
    return (AmbientLight(), PointLight(position=tuple(eye + offset)))


# --- parsing -----------------------------------------------------------------

def _read_document(src: str, suffix: str) -> dict:
    try:
        with open(src, "rb") as fh:
            raw = fh.read()
    except FileNotFoundError:
        raise SceneError(f"{src}: no such file") from None
    except IsADirectoryError:
        raise SceneError(f"{src}: is a directory, not a scene file") from None
    except OSError as exc:
        raise SceneError(f"{src}: cannot read ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
        return tomllib.loads(text) if suffix == ".toml" else json.loads(text)
    except UnicodeDecodeError:
        raise SceneError(f"{src}: not a text file (invalid UTF-8)") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{src}: TOML syntax error: {exc}") from None
    except json.JSONDecodeError as exc:
        raise SceneError(f"{src}: JSON syntax error at line {exc.lineno}, column {exc.colno}: {exc.msg}") from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer past Python's 4300-digit limit
        raise SceneError(f"{src}: cannot read ({str(exc).splitlines()[0][:120]})") from None


_MATERIAL = {
    "ka": (S.rgb(1.0), Material.ka),
    "kd": (S.rgb(1.0), Material.kd),
    "ks": (S.rgb(1.0), Material.ks),
    "shininess": (S.number(0.0), Material.shininess),
}
_ATTENUATION = S.vec3()
_LIGHT_FIELDS = {
    "ambient": {"intensity": (S.rgb(), S.REQUIRED)},
    "directional": {"direction": (S.vec3(nonzero=True), S.REQUIRED), "intensity": (S.rgb(), S.REQUIRED)},
    "point": {
        "position": (S.vec3(), S.REQUIRED),
        "intensity": (S.rgb(), S.REQUIRED),
        "attenuation": (_ATTENUATION, (1.0, 0.0, 0.0)),
    },
    "spot": {
        "position": (S.vec3(), S.REQUIRED),
        "direction": (S.vec3(nonzero=True), S.REQUIRED),
        "intensity": (S.rgb(), S.REQUIRED),
        "cutoff": (S.number(0.0, 180.0), S.REQUIRED),
        "inner": (S.number(0.0, 180.0), None),
        "exponent": (S.number(0.0), 0.0),
        "attenuation": (_ATTENUATION, (1.0, 0.0, 0.0)),
    },
}
_LIGHT_CLASSES = {"ambient": AmbientLight, "directional": DirectionalLight, "point": PointLight, "spot": SpotLight}
_CAMERA = {
    "eye": (S.vec3(), None),
    "target": (S.vec3(), None),
    "up": (S.vec3(nonzero=True), Camera.up),
    "fov": (S.number(0.0, 180.0, lo_open=True, hi_open=True), Camera.fov),
    "near": (S.number(0.0, lo_open=True), None),
    "far": (S.number(0.0, lo_open=True), None),
}
_RENDER = {
    "shading": (S.choice(*SHADINGS), RenderSettings.shading),
    "width": (S.integer(1, MAX_SIZE), RenderSettings.width),
    "height": (S.integer(1, MAX_SIZE), RenderSettings.height),
    "background": (S.rgb(), RenderSettings.background),
    "srgb": (S.boolean, RenderSettings.srgb),
    "two_sided": (S.boolean, RenderSettings.two_sided),
}
_TOP = {"mesh": None, "objects": None, "material": None, "lights": None, "camera": None, "render": None}
_OBJECT = {"mesh": (lambda v, p: v, S.REQUIRED), "material": (lambda v, p: v, None), "name": (S.string, ""),
           "texture": (S.string, None), "texture_wrap": (S.choice("repeat", "clamp"), "repeat")}


def _build(data, source: str, base_dir: str | None = None) -> Scene:
    if base_dir is None:
        base_dir = os.path.dirname(os.path.abspath(source))
    top = S.check_table(data, {k: (lambda v, p: v, None) for k in _TOP}, "")
    if top["mesh"] is not None and top["objects"] is not None:
        raise S.Invalid("objects", "give [mesh] (one object) or [[objects]], not both")
    if top["mesh"] is None and top["objects"] is None:
        raise S.Invalid("mesh", "missing required table (give path = ... or primitive = ..., or [[objects]])")
    table = lambda key: {} if top[key] is None else top[key]  # absent is empty; `material = 0` is an error
    material = Material(**S.check_table(table("material"), _MATERIAL, "material"))
    top_keys = {k: getattr(material, k) for k in table("material")} if isinstance(table("material"), dict) else {}
    if top["mesh"] is not None:
        objects = objects_from_parts(_build_parts(top["mesh"], base_dir, source), top_keys)
    else:
        objects = _build_objects(top["objects"], base_dir, source, top_keys)
    bounds = bounds_of(objects)
    render = RenderSettings(**S.check_table(table("render"), _RENDER, "render"))
    camera = _build_camera(table("camera"), bounds, render)
    if top["lights"] is None:
        lights = default_lights(bounds, camera)
    else:
        if not isinstance(top["lights"], list):
            raise S.Invalid("lights", "expected an array of tables ([[lights]])")
        lights = tuple(_build_light(item, f"lights[{i}]") for i, item in enumerate(top["lights"]))
    return Scene(objects=objects, material=material, lights=lights, camera=camera, render=render, source=source)


def _build_objects(items, base_dir: str, source: str, top_keys: dict) -> tuple[Object, ...]:
    if not isinstance(items, list) or not items:
        raise S.Invalid("objects", "expected a non-empty array of tables ([[objects]])")
    out = []
    for i, item in enumerate(items):
        path = f"objects[{i}]"
        if not isinstance(item, dict):
            raise S.Invalid(path, "expected a table")
        t = S.check_table(item, _OBJECT, path)
        parts = _build_parts(t["mesh"], base_dir, source, f"{path}.mesh")
        keys = None
        if t["material"] is not None:
            if not isinstance(t["material"], dict):
                raise S.Invalid(f"{path}.material", "expected a table")
            checked = Material(**S.check_table(t["material"], _MATERIAL, f"{path}.material"))
            keys = {k: getattr(checked, k) for k in t["material"]}
        made = objects_from_parts(parts, top_keys, keys, t["name"])
        if t["texture"] is not None:  # a picture the scene puts on the object: it wins over the file's
            image = t["texture"] if os.path.isabs(t["texture"]) else os.path.join(base_dir, t["texture"])
            try:
                texture = Texture.open(image, t["texture_wrap"], t["texture_wrap"])
            except MeshError as exc:
                raise S.Invalid(f"{path}.texture", str(exc)) from None
            if any(o.mesh.uvs is None for o in made):
                raise S.Invalid(f"{path}.texture", "the mesh has no texture coordinates to put it on")
            made = tuple(dataclasses.replace(o, texture=texture) for o in made)
        out += made
    return tuple(out)


def _build_parts(table, base_dir: str, source: str, where: str = "mesh") -> list[Part]:
    if not isinstance(table, dict):
        raise S.Invalid(where, "expected a table")
    if ("path" in table) == ("primitive" in table):
        raise S.Invalid(where, "give exactly one of path = ... or primitive = ...")
    transform = S.matrix4(table["transform"], f"{where}.transform") if "transform" in table else None
    table = {k: v for k, v in table.items() if k != "transform"}
    parts = _load_mesh_table(table, base_dir, where)
    if transform is None:
        return parts
    try:
        return [dataclasses.replace(p, mesh=p.mesh.transformed(transform)) for p in parts]
    except MeshError as exc:
        raise S.Invalid(f"{where}.transform", str(exc).split(": ", 1)[-1]) from None


def _load_mesh_table(table: dict, base_dir: str, where: str = "mesh") -> list[Part]:
    if "path" in table:
        fields = {"path": (S.string, S.REQUIRED), "normals": (S.choice(*NORMAL_MODES), "auto"),
                  "crease": (S.number(0.0, 180.0), "auto")}
        t = S.check_table(table, fields, where)
        path = t["path"] if os.path.isabs(t["path"]) else os.path.join(base_dir, t["path"])
        if t["normals"] == "exact":
            raise S.Invalid(f"{where}.normals",
                            "'exact' is for primitives; a mesh file can use auto, angle, area, uniform or file")
        return load_parts(path, normals=t["normals"], crease=t["crease"])
    name = S.choice(*PARAMETERS)(table["primitive"], f"{where}.primitive")
    params = {k: (_primitive_param(k), None) for k in PARAMETERS[name]}
    fields = {"primitive": (S.string, S.REQUIRED), "normals": (S.choice(*NORMAL_MODES), "exact"), **params}
    t = S.check_table(table, fields, where)
    if t["normals"] in ("file", "auto"):
        raise S.Invalid(f"{where}.normals", "a primitive stores no file normals; use exact, angle, area or uniform")
    given = {k: v for k, v in t.items() if k in PARAMETERS[name] and v is not None}
    try:
        return [Part(make_primitive(name, normals=t["normals"], **given))]
    except (SceneError, MeshError) as exc:
        raise S.Invalid(where, str(exc)) from None


def _primitive_param(key: str) -> S.Field:
    # The bounds live with the generators (primitives.MIN_INT); 4096 keeps a typo from asking for billions of faces.
    if key in MIN_INT:
        return S.integer(MIN_INT[key], 4096)
    return S.number(0.0, lo_open=True)


def _build_camera(table, mesh: Mesh, render: RenderSettings) -> Camera:
    t = S.check_table(table, _CAMERA, "camera")
    framed = default_camera(mesh, render, fov=t["fov"])
    eye = t["eye"] if t["eye"] is not None else framed.eye
    target = t["target"] if t["target"] is not None else (framed.target if t["eye"] is None else tuple(mesh.center))
    camera = Camera(eye=tuple(eye), target=tuple(target), up=t["up"], fov=t["fov"], near=t["near"], far=t["far"],
                    framing=t["eye"] is None)
    check_camera(camera)
    return camera


def check_camera(camera: Camera) -> None:
    """What a camera needs beyond its fields' types: a view direction, an up, ordered planes."""
    view = np.subtract(camera.target, camera.eye)
    if not usable(view):
        raise S.Invalid("camera.eye", "the eye and the target are the same point")
    if not usable(np.cross(unit(view), unit(camera.up))) or \
            np.linalg.norm(np.cross(unit(view), unit(camera.up))) <= 1e-9:
        raise S.Invalid("camera.up", "is parallel to the view direction")
    if camera.near is not None and camera.far is not None and not camera.near < camera.far:
        raise S.Invalid("camera.near", f"must be less than far ({camera.far:g})")


def _build_light(item, path: str) -> Light:
    if not isinstance(item, dict):
        raise S.Invalid(path, "expected a table")
    if "type" not in item:
        raise S.Invalid(f"{path}.type", f"missing required key; one of {', '.join(LIGHT_TYPES)}")
    kind = S.choice(*LIGHT_TYPES)(item["type"], f"{path}.type")
    fields = {"type": (S.string, S.REQUIRED), **_LIGHT_FIELDS[kind]}
    t = S.check_table(item, fields, path)
    del t["type"]
    if "attenuation" in t:
        att = t["attenuation"]
        if min(att) < 0:
            raise S.Invalid(f"{path}.attenuation", f"terms must be >= 0, got {list(att)}")
        if not any(att):
            raise S.Invalid(f"{path}.attenuation", "all three terms are zero: the light would be infinitely bright")
    if kind == "spot" and t["inner"] is not None and t["inner"] > t["cutoff"]:
        raise S.Invalid(f"{path}.inner", f"must not exceed cutoff ({t['cutoff']:g}), got {t['inner']:g}")
    return _LIGHT_CLASSES[kind](**t)


def validate_lights(lights, source: str = "<scene>") -> tuple[Light, ...]:
    """Check lights built in Python with the same rules as a scene file's."""
    out = []
    for i, light in enumerate(lights):
        if not isinstance(light, (AmbientLight, DirectionalLight, PointLight, SpotLight)):
            raise SceneError(f"{source}: lights[{i}]: expected a light object, got {type(light).__name__}")
        data = {k: v for k, v in dataclasses.asdict(light).items() if v is not None}
        try:
            out.append(_build_light(data, f"lights[{i}]"))
        except S.Invalid as exc:
            raise S.scene_error(source, exc) from None
    return tuple(out)
