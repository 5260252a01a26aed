"""Reading scene files: TOML or JSON (the same keys) into a ``Scene``.

The document read with errors that name the file, the top-level and object tables, mesh tables
(a file path or a primitive, with a transform), the camera table with its fitted defaults, the
lights array, and a mesh file's parts as objects. Every value is checked with its key path; the
rules a scene obeys however it is made (the field tables, ``check_camera``, ``light_from_table``)
live with the data model in ``scene``, which this module builds on. Pure Python and numpy; no GL.
"""

from __future__ import annotations

import dataclasses
import json
import os
import tomllib

import numpy as np

from shadeview.model import schema as S
from shadeview.core.errors import MeshError, SceneError
from shadeview.core.files import allowing, read_regular
from shadeview.io.loaders import file_cameras, file_lights, load_parts
from shadeview.model.lights import check_light_count
from shadeview.model.mesh import NORMAL_MODES, Mesh, Part, checked_instances
from shadeview.model.primitives import MIN_INT, PARAMETERS, make_primitive
from shadeview.model.scene import (CAMERA_FIELDS, RENDER_FIELDS, AmbientLight, Camera, Object, RenderSettings, Scene,
    bounds_of, check_camera, default_camera, default_lights, file_lights_note, light_from_table, material_from_keys)
from shadeview.model.materials import check_model_keys
from shadeview.model.texture import WRAPS, Texture


# Tables and arrays nest at most this deep in a scene file or a manifest (a scene needs 6: the document,
# objects, objects[0], its mesh, its transform, a row); past it, one line, before any check walks the document.
MAX_NESTING = 32


def load_scene(path: str | os.PathLike) -> Scene:
    """A ``.toml`` or ``.json`` scene file, or a bare mesh file's default scene (``Scene.load``)."""
    src = os.fspath(path)
    suffix = os.path.splitext(src)[1].lower()
    if suffix not in (".toml", ".json"):
        return Scene.from_mesh(src)
    data = read_document(src, suffix)
    try:
        return _build(data, src)
    except S.Invalid as exc:
        raise S.scene_error(src, exc) from None


def scene_from_dict(data: dict, source: str = "<dict>", base_dir: str = ".") -> Scene:
    """A scene from a document's tables, already parsed (``Scene.from_dict``)."""
    try:
        return _build(data, source, base_dir)
    except S.Invalid as exc:
        raise S.scene_error(source, exc) from None


def mesh_file_objects(path: str | os.PathLike, normals: str = "auto", crease="auto") -> tuple[Object, ...]:
    """A mesh file's objects, one per part, with what the file says of each (``Scene.from_mesh``)."""
    return objects_from_parts(load_parts(path, normals=normals, crease=crease), {})


def mesh_file_lights(path: str | os.PathLike) -> tuple:
    """A mesh file's own lights (glTF's KHR_lights_punctual), placed in world coordinates (``Scene.from_mesh``)."""
    return tuple(file_lights(path))


def objects_from_parts(parts, top: dict, table: dict | None = None, name: str = "") -> tuple[Object, ...]:
    """Objects of a file's parts. Material, key by key: the scene's object ``table``,
    else the file (the fields its Material has from the file, ``Part.file_keys``), else ``top`` (the keys the
    scene's [material] sets), else the defaults. Where the scene sets none over them, the file's Material
    goes on as its loader made and checked it; a mixed one is checked here, so ``Scene`` need not again."""
    out = []
    for part in parts:
        material = part.material
        over = {**{k: v for k, v in top.items() if material is None or k not in part.file_keys}, **(table or {})}
        if material is not None and over:
            material = material_from_keys({**dataclasses.asdict(material), **over})
        elif material is None and table:
            material = material_from_keys(over)
        label = name if len(parts) == 1 else (f"{name}/{part.name}" if name else part.name)
        out.append(Object(part.mesh, material, label or (name if len(parts) == 1 else ""), part.texture,
                          part.normal_map, part.normal_scale, part.emission_map, part.linear_workflow,
                          instances=part.instances, material_maps=part.material_maps))
    return tuple(out)


def read_document(src: str, suffix: str) -> dict:
    """The parsed TOML or JSON document; a missing, unreadable or malformed file is a one-line SceneError."""
    if os.path.isdir(src):
        raise SceneError(f"{src}: is a directory, not a scene file")
    try:
        raw = read_regular(src, SceneError)  # a FIFO or a device: its read would wait for ever
    except FileNotFoundError:
        raise SceneError(f"{src}: no such file") from None
    except OSError as exc:
        raise SceneError(f"{src}: cannot read ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
        data = tomllib.loads(text) if suffix == ".toml" else json.loads(text)
    except RecursionError:  # the parsers recurse once a level: Python's stack ran out first
        raise SceneError(f"{src}: tables and arrays nested deeper than {MAX_NESTING} levels (the limit)") from None
    except UnicodeDecodeError:
        raise SceneError(f"{src}: not a text file (invalid UTF-8)") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{src}: TOML syntax error: {exc}") from None
    except json.JSONDecodeError as exc:
        raise SceneError(f"{src}: JSON syntax error at line {exc.lineno}, column {exc.colno}: {exc.msg}") from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer past Python's 4300-digit limit
        raise SceneError(f"{src}: cannot read ({str(exc).splitlines()[0][:120]})") from None
    if _depth(data) > MAX_NESTING:  # before any check walks it: messages and copies would recurse too
        raise SceneError(f"{src}: tables and arrays nested deeper than {MAX_NESTING} levels (the limit)")
    return data


def _depth(data) -> int:
    """How deep tables and arrays nest in a parsed document (a scalar is 0), walked without recursion;
    it stops counting past MAX_NESTING."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, (dict, list)):
            deepest = max(deepest, depth)
            if depth <= MAX_NESTING:
                stack.extend((v, depth + 1) for v in (value.values() if isinstance(value, dict) else value))
    return deepest


_TOP = {"mesh": None, "objects": None, "material": None, "lights": None, "camera": None, "render": None,
        "caption": None}
_OBJECT = {"mesh": (lambda v, p: v, S.REQUIRED), "material": (lambda v, p: v, None), "name": (S.string, ""),
           "texture": (S.string, None), "texture_wrap": (S.choice(*WRAPS), "repeat"),
           "normal_map": (S.string, None), "normal_scale": (S.number(), 1.0), "emission_map": (S.string, None)}


def _build(data, source: str, base_dir: str | None = None) -> Scene:
    if base_dir is None:
        base_dir = os.path.dirname(os.path.abspath(source))
    top = S.check_table(data, {k: (lambda v, p: v, None) for k in _TOP}, "")
    if top["mesh"] is not None and top["objects"] is not None:
        raise S.Invalid("objects", "give [mesh] (one object) or [[objects]], not both")
    if top["mesh"] is None and top["objects"] is None:
        raise S.Invalid("mesh", "missing required table (give path = ... or primitive = ..., or [[objects]])")
    if isinstance(top["lights"], list):
        check_light_count(top["lights"], source)  # before any mesh loads, or any light is built and checked
    table = lambda key: {} if top[key] is None else top[key]  # absent is empty; `material = 0` is an error
    material = material_from_keys(table("material"), "material")
    check_model_keys(table("material"), "material")
    top_keys = {k: getattr(material, k) for k in table("material")} if isinstance(table("material"), dict) else {}
    if top["mesh"] is not None:
        objects = objects_from_parts(_build_parts(top["mesh"], base_dir, source), top_keys)
    else:
        objects = _build_objects(top["objects"], base_dir, source, top_keys)
    bounds = bounds_of(objects)
    render = RenderSettings(**S.check_table(table("render"), RENDER_FIELDS, "render"))
    camera_path, folders = _first_mesh_path(top, base_dir)
    with allowing(folders):  # the file's cameras are read with the folders its mesh table allows
        camera = _build_camera(table("camera"), bounds, render, camera_path)
    placed = _mesh_file_lights(top, base_dir)
    note = None
    if top["lights"] is None and placed:
        lights, note = (AmbientLight(),) + placed, file_lights_note(len(placed))
    elif top["lights"] is None:
        lights = default_lights(bounds, camera)
    else:
        if not isinstance(top["lights"], list):
            raise S.Invalid("lights", "expected an array of tables ([[lights]])")
        lights = tuple(light_from_table(item, f"lights[{i}]") for i, item in enumerate(top["lights"]))
        if placed:
            note = f"the scene file's {len(lights)} (the mesh file's {len(placed)} KHR_lights_punctual lights are not used)"
    return Scene(objects=objects, material=material, lights=lights, camera=camera, render=render, source=source,
                 caption=_caption(top["caption"]), lights_note=note)


def _mesh_file_lights(top: dict, base_dir: str) -> tuple:
    """The lights of the scene's glTF mesh files, each moved by its mesh table's transform (a table's instances
    place copies of its geometry, not of its lights). The tables were checked when their meshes loaded."""
    tables = [top["mesh"]] if top["mesh"] is not None else [item["mesh"] for item in top["objects"]]
    out = []
    for table in tables:
        path = table.get("path")
        if not isinstance(path, str) or not path.lower().endswith((".gltf", ".glb")):
            continue
        path = path if os.path.isabs(path) else os.path.join(base_dir, path)
        with allowing(os.path.join(base_dir, f) for f in table.get("folders", ())):
            lights = file_lights(path)
        if "transform" in table:
            m = np.asarray(S.matrix4(table["transform"], "mesh.transform"), dtype=np.float64)
            lights = [_moved_light(light, m) for light in lights]
        out += lights
    return tuple(out)


def _moved_light(light, m: np.ndarray):
    """``light`` under the 4×4 ``m``: its position as a point, its direction as a direction (re-normalised)."""
    changes = {}
    if hasattr(light, "position"):
        changes["position"] = tuple(float(v) for v in m[:3, :3] @ light.position + m[:3, 3])
    if hasattr(light, "direction"):
        d = m[:3, :3] @ np.asarray(light.direction, dtype=np.float64)
        if not np.linalg.norm(d) > 0.0:
            raise S.Invalid("mesh.transform", "is singular: it leaves the file's lights no direction")
        changes["direction"] = tuple(float(v) for v in d / np.linalg.norm(d))
    return dataclasses.replace(light, **changes)


def _caption(value) -> dict | None:
    """``caption = "..."`` (English) or ``caption = { en = "...", fr = "..." }``: the sentence under the picture."""
    if value is None:
        return None
    if isinstance(value, str):
        return {"en": value}
    table = S.check_table(value, {"en": (S.string, None), "fr": (S.string, None)}, "caption")
    if table["en"] is None and table["fr"] is None:
        raise S.Invalid("caption", "expected a string, or a table of en and fr")
    return {k: v for k, v in table.items() if v is not None}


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
            checked = material_from_keys(t["material"], f"{path}.material")
            check_model_keys(t["material"], f"{path}.material")
            keys = {k: getattr(checked, k) for k in t["material"]}
        made = objects_from_parts(parts, top_keys, keys, t["name"])
        # Pictures the scene puts on the object win over the file's.
        if t["texture"] is not None:
            texture = _picture(t["texture"], t["texture_wrap"], made, base_dir, f"{path}.texture")
            made = tuple(dataclasses.replace(o, texture=texture) for o in made)
        if t["normal_map"] is not None:
            normal_map = _picture(t["normal_map"], t["texture_wrap"], made, base_dir, f"{path}.normal_map")
            made = tuple(dataclasses.replace(o, normal_map=normal_map, normal_scale=t["normal_scale"]) for o in made)
        elif "normal_scale" in item:
            made = tuple(dataclasses.replace(o, normal_scale=t["normal_scale"]) for o in made)  # the file's map
        if t["emission_map"] is not None:
            emission_map = _picture(t["emission_map"], t["texture_wrap"], made, base_dir, f"{path}.emission_map")
            made = tuple(dataclasses.replace(o, emission_map=emission_map) for o in made)
        out += made
    return tuple(out)


def _picture(name: str, wrap: str, objects, base_dir: str, where: str) -> Texture:
    """A picture a scene file names for its objects, relative to the scene's folder."""
    image = name if os.path.isabs(name) else os.path.join(base_dir, name)
    try:
        picture = Texture.open(image, wrap, wrap)
    except MeshError as exc:
        raise S.Invalid(where, str(exc)) from None
    if any(o.mesh.uvs is None for o in objects):
        raise S.Invalid(where, "the mesh has no texture coordinates to put it on")
    return picture


def _build_parts(table, base_dir: str, source: str, where: str = "mesh") -> list[Part]:
    if not isinstance(table, dict):
        raise S.Invalid(where, "expected a table")
    if ("path" in table) == ("primitive" in table):
        raise S.Invalid(where, "give exactly one of path = ... or primitive = ...")
    transform = S.matrix4(table["transform"], f"{where}.transform") if "transform" in table else None
    instances = _instances(table["instances"], f"{where}.instances") if "instances" in table else None
    table = {k: v for k, v in table.items() if k not in ("transform", "instances")}
    parts = _load_mesh_table(table, base_dir, where)
    if transform is not None:
        try:
            # A part the file instances keeps its mesh in its own frame: the transform goes on its instances.
            parts = [dataclasses.replace(p, mesh=p.mesh.transformed(transform)) if p.instances is None
                     else dataclasses.replace(p, instances=np.asarray(transform) @ p.instances) for p in parts]
        except MeshError as exc:
            raise S.Invalid(f"{where}.transform", str(exc).split(": ", 1)[-1]) from None
    if instances is None:
        return parts
    out = []
    for p in parts:  # each of the scene's instances places every instance the file gives
        own = p.instances if p.instances is not None else np.eye(4)[None]
        placed = (instances[:, None] @ own[None]).reshape(-1, 4, 4)
        try:
            out.append(dataclasses.replace(p, instances=checked_instances(placed, p.mesh.n_faces, "")))
        except MeshError as exc:
            raise S.Invalid(f"{where}.instances", str(exc).removeprefix(": ")) from None
    return out


def _instances(value, path: str) -> np.ndarray:
    """A mesh table's ``instances``: a non-empty list whose items are translations [x, y, z] or 4×4
    model matrices (four rows of four numbers), as (N, 4, 4) float64."""
    if not isinstance(value, list) or not value:
        raise S.Invalid(path, "expected a non-empty list of translations [x, y, z] or 4x4 matrices")
    out = np.tile(np.eye(4), (len(value), 1, 1))
    for i, item in enumerate(value):
        if isinstance(item, (list, tuple)) and len(item) == 3:
            out[i, :3, 3] = S.vec3()(item, f"{path}[{i}]")
        elif isinstance(item, (list, tuple)) and len(item) == 4:
            out[i] = S.matrix4(item, f"{path}[{i}]")
        else:
            raise S.Invalid(f"{path}[{i}]", "expected a translation [x, y, z] or a 4x4 matrix (4 rows of 4 numbers)")
    return out


def _load_mesh_table(table: dict, base_dir: str, where: str = "mesh") -> list[Part]:
    if "path" in table:
        t = S.check_table(table, MESH_FILE_FIELDS, where)
        path = t["path"] if os.path.isabs(t["path"]) else os.path.join(base_dir, t["path"])
        if t["normals"] == "exact":
            raise S.Invalid(f"{where}.normals",
                            "'exact' is for primitives; a mesh file can use auto, angle, area, uniform or file")
        with allowing(os.path.join(base_dir, f) for f in t["folders"]):  # besides the mesh file's own folder
            return load_parts(path, normals=t["normals"], crease=t["crease"])
    name = S.choice(*PARAMETERS)(table["primitive"], f"{where}.primitive")
    t = S.check_table(table, mesh_primitive_fields(name), where)
    if t["normals"] in ("file", "auto"):
        raise S.Invalid(f"{where}.normals", "a primitive stores no file normals; use exact, angle, area or uniform")
    given = {k: v for k, v in t.items() if k in PARAMETERS[name] and v is not None}
    try:
        return [Part(make_primitive(name, normals=t["normals"], **given))]
    except (SceneError, MeshError) as exc:
        raise S.Invalid(where, str(exc)) from None


def mesh_primitive_fields(name: str | None = None) -> dict:
    """A primitive's mesh table: its own parameters (every primitive's where ``name`` is None, for the docs)."""
    keys = PARAMETERS[name] if name else dict.fromkeys(k for p in PARAMETERS.values() for k in p)
    params = {k: (_primitive_param(k), None) for k in keys}
    return {"primitive": (S.choice(*PARAMETERS), S.REQUIRED), "normals": (S.choice(*NORMAL_MODES), "exact"), **params}


def _folders(value, path) -> tuple[str, ...]:
    """mesh.folders: folders (relative to the scene file) where the files a mesh names may also lie."""
    if not isinstance(value, list):
        raise S.Invalid(path, "expected a list of folders, e.g. [\"../textures\"]")
    return tuple(S.string(v, f"{path}[{i}]") for i, v in enumerate(value))


def _primitive_param(key: str) -> S.Field:
    # The bounds live with the generators (primitives.MIN_INT); 4096 keeps a typo from asking for billions of faces.
    if key in MIN_INT:
        return S.integer(MIN_INT[key], 4096)
    return S.number(0.0, lo_open=True)


# The keys of a mesh table that names a file (a primitive's are mesh_primitive_fields), and the two keys either
# kind takes, checked by _build_parts before the rest. The docs' schema page is generated from these tables.
MESH_FILE_FIELDS = {"path": (S.string, S.REQUIRED), "normals": (S.choice(*NORMAL_MODES), "auto"),
                    "crease": (S.number(0.0, 180.0), "auto"), "folders": (_folders, ())}
MESH_PLACEMENT_FIELDS = {"transform": (S.matrix4, None), "instances": (_instances, None)}


# A scene file's camera table: a Camera's fields, or the mesh file's camera N (glTF cameras on nodes).
FILE_CAMERA_FIELDS = {**CAMERA_FIELDS, "from_file": (S.integer(0, 1_000_000), None)}


def _first_mesh_path(top: dict, base_dir: str) -> tuple[str | None, list[str]]:
    """The file of the scene's [mesh], else of its first object read from a file: where camera.from_file looks;
    and the folders its table allows (already checked, when its mesh was loaded)."""
    if top["mesh"] is not None:
        tables = [top["mesh"]]
    else:
        tables = [item.get("mesh") for item in top["objects"] or [] if isinstance(item, dict)]
    for mesh in tables:
        if isinstance(mesh, dict) and isinstance(mesh.get("path"), str):
            folders = [os.path.join(base_dir, f) for f in mesh.get("folders", ())]
            return mesh["path"] if os.path.isabs(mesh["path"]) else os.path.join(base_dir, mesh["path"]), folders
    return None, []


def file_camera(path: str | None, index: int, where: str = "camera.from_file") -> Camera:
    """Camera ``index`` of the mesh file ``path`` (glTF's cameras on nodes, in the scene's node order)."""
    cameras = [] if path is None else file_cameras(path)
    if not cameras:
        raise S.Invalid(where, f"{path or 'the scene'} holds no camera" if path else "the scene has no mesh file")
    if index >= len(cameras):
        raise S.Invalid(where, f"camera {index}: {path} holds {len(cameras)} (0 to {len(cameras) - 1})")
    eye, target, up, fov, near, far, half = cameras[index]
    camera = Camera(eye=eye, target=target, up=up, fov=fov, near=near, far=far, ortho_half_height=half)
    check_camera(camera)
    return camera


def _build_camera(table, mesh: Mesh, render: RenderSettings, mesh_path: str | None = None) -> Camera:
    t = S.check_table(table, FILE_CAMERA_FIELDS, "camera")
    if t["from_file"] is not None:
        if any(key in table for key in CAMERA_FIELDS):
            raise S.Invalid("camera.from_file", "the file's camera is the whole camera: give no other camera key")
        return file_camera(mesh_path, t["from_file"])
    framed = default_camera(mesh, render, fov=t["fov"])
    eye = t["eye"] if t["eye"] is not None else framed.eye
    target = t["target"] if t["target"] is not None else (framed.target if t["eye"] is None else tuple(mesh.center))
    camera = Camera(eye=tuple(eye), target=tuple(target), up=t["up"], fov=t["fov"], near=t["near"], far=t["far"],
                    ortho_half_height=t["ortho_half_height"], framing=t["eye"] is None)
    check_camera(camera)
    return camera
