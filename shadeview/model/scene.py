"""The scene: its objects, default material, lights, camera and render settings, checked where they enter.

``Scene.__post_init__`` applies the rules every scene obeys however it is made (the field tables and checks
of ``materials``, ``lights`` and ``settings``), ``Scene.replace`` is the one way to copy a scene, and a scene
derives its lights by type, bounding sphere, default camera and lights. The parts live by concept beside it
(``materials``, ``lights``, ``settings``, ``objects``); this module re-exports their public names, which the
package's facade and every layer above import from here. Reading scene files (TOML/JSON) lives in
``scene_file``; ``Scene.load`` and ``Scene.from_dict`` hand over to it. Pure Python and numpy; no GL.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from functools import cached_property

from shadeview.core.errors import MeshError, SceneError
from shadeview.model import schema as S
from shadeview.model.lights import (LIGHT_TYPES, AmbientLight, DirectionalLight, Light, LightsByType, PointLight,
    SpotLight, default_lights, light_from_table, lights_by_type, validate_lights)
from shadeview.model.materials import (ALPHA_MODES, ILLUMINATIONS, MATERIAL_FIELDS, RGB, Material, checked_material,
    linear_material, material_from_keys)
from shadeview.model.mesh import Mesh, checked_instances, merge_meshes
from shadeview.model.objects import Bounds, Extent, Object, bounds_of, instanced_extent, merged_bounds
from shadeview.model.settings import (CAMERA_FIELDS, DEFAULT_VIEW, MAX_SIZE, RENDER_FIELDS, Camera, RenderSettings,
    check_camera, default_camera)
from shadeview.model.texture import MaterialMaps, Texture

__all__ = [  # the names this module has always offered, wherever they are defined now
    "ALPHA_MODES", "CAMERA_FIELDS", "DEFAULT_VIEW", "LIGHT_TYPES", "MATERIAL_FIELDS", "MAX_SIZE", "RENDER_FIELDS", "RGB",
    "AmbientLight", "Bounds", "Camera", "DirectionalLight", "Extent", "Light", "LightsByType", "Material", "Object",
    "PointLight", "RenderSettings", "Scene", "SpotLight", "bounds_of", "check_camera", "checked_material",
    "default_camera", "default_lights", "instanced_extent", "light_from_table", "lights_by_type", "linear_material",
    "material_from_keys", "merged_bounds", "validate_lights", "wire",
]


# The data model never imports a layer above it. What it offers that needs one (reading a file, the notebook's
# picture) is wired in by the package's facade, shadeview/__init__.py, which sits above every layer.
_WIRED: dict = {}


def wire(**functions) -> None:
    """Fill the data model's hooks: ``load_scene``, ``scene_from_dict``, ``mesh_file_objects``,
    ``mesh_file_lights``, ``inline_png``."""
    _WIRED.update(functions)


def _wired(name: str):
    try:
        return _WIRED[name]
    except KeyError:
        raise RuntimeError(f"shadeview.model.scene: {name} is not wired (import shadeview, not only its data model)") \
            from None


def file_lights_note(n: int) -> str:
    """The note of a scene lit by its mesh file's own lights (with the default ambient, which glTF lacks)."""
    return f"the file's {n} (KHR_lights_punctual), with the default ambient"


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
    # The sentence drawn under the picture (a scene file's ``caption``): {language: text}, "en" the default.
    caption: dict | None = None
    # Where the lights came from, where a mesh file holds lights of its own (glTF's KHR_lights_punctual): a
    # phrase the command line's note and the viewer's status line show, e.g. "the file's 3 (KHR_lights_punctual)";
    # None where the file holds none.
    lights_note: str | None = None

    def _check_material_maps(self, obj: Object, where: str) -> None:
        """An object's glTF material pictures: Textures, on texture coordinates the mesh has."""
        maps = obj.material_maps
        if not isinstance(maps, MaterialMaps):
            raise SceneError(f"{self.source}: {where}: material_maps: expected a shadeview MaterialMaps")
        for name in ("metallic_roughness", "occlusion", "transmission", "thickness"):
            picture = getattr(maps, name)
            if picture is None:
                continue
            if not isinstance(picture, Texture):
                raise SceneError(f"{self.source}: {where}: material_maps.{name}: expected a shadeview Texture")
            if (obj.mesh.uvs2 if picture.uv_set == 1 else obj.mesh.uvs) is None:
                raise SceneError(f"{self.source}: {where}: the {name.replace('_', '-')} picture needs the texture "
                                 f"coordinates of its uv_set {picture.uv_set}, and the mesh has none")
        if not (isinstance(maps.occlusion_strength, (int, float)) and 0.0 <= maps.occlusion_strength <= 1.0):
            raise SceneError(f"{self.source}: {where}: material_maps.occlusion_strength: expected a number in [0, 1]")

    def _texture_for_illumination(self, obj: Object) -> Object:
        """``obj`` with the texture its material's illumination reads, where its pictures hold one for each
        (``MaterialMaps.textures``: a specular-glossiness material converted for pbr), so that a scene's
        [material], ``--illumination`` or the viewer's key switches its picture with its formula."""
        maps = obj.material_maps
        if not isinstance(maps, MaterialMaps) or maps.textures is None:
            return obj
        if not (isinstance(maps.textures, tuple) and len(maps.textures) == 2):
            raise SceneError(f"{self.source}: material_maps.textures: expected (phong's texture, pbr's texture)")
        material = obj.material if obj.material is not None else self.material
        wanted = maps.textures[getattr(material, "illumination", None) == "pbr"]
        return obj if wanted is obj.texture else dataclasses.replace(obj, texture=wanted)

    def replace(self, **changes) -> "Scene":
        """A copy with ``changes``: the one way to copy a scene. A new ``mesh`` replaces the single
        object's mesh (its material, name and texture kept), new ``objects`` the mesh. The copy is
        made through ``__init__``, so it is checked like a new scene and derives its bounds afresh."""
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
            obj = self._texture_for_illumination(obj)
            for name in ("texture", "normal_map", "emission_map"):
                if getattr(obj, name) is not None and not isinstance(getattr(obj, name), Texture):
                    raise SceneError(f"{self.source}: {where}: {name}: expected a shadeview Texture")
                if getattr(obj, name) is not None and obj.mesh.uvs is None:
                    raise SceneError(f"{self.source}: {where}: a {name.replace('_', ' ')} needs texture coordinates, "
                                     "and the mesh has none")
                if getattr(obj, name) is not None and getattr(obj, name).uv_set == 1:
                    if name == "normal_map":
                        raise SceneError(f"{self.source}: {where}: a normal map reads the first texture coordinates, "
                                         "which its tangents follow (uv_set 0)")
                    if obj.mesh.uvs2 is None:
                        raise SceneError(f"{self.source}: {where}: the {name.replace('_', ' ')} reads the second "
                                         "texture coordinates (uv_set 1), and the mesh has none")
            if obj.material_maps is not None:
                self._check_material_maps(obj, where)
            if not (isinstance(obj.normal_scale, (int, float)) and math.isfinite(obj.normal_scale)):
                raise SceneError(f"{self.source}: {where}: normal_scale: expected a finite number")
            if obj.instances is not None:
                try:
                    checked_matrices = checked_instances(obj.instances, obj.mesh.n_faces, "")
                    if checked_matrices is not obj.instances:  # else a copied scene keeps its object and extent
                        obj = dataclasses.replace(obj, instances=checked_matrices)
                except MeshError as exc:
                    raise SceneError(f"{self.source}: {where}.instances: {str(exc).removeprefix(': ')}") from None
            if obj.material is not None:
                try:
                    material = checked_material(obj.material, f"{where}.material")  # once: a file's is already
                except S.Invalid as exc:
                    raise S.scene_error(self.source, exc) from None
                if material is not obj.material:
                    obj = dataclasses.replace(obj, material=material)
            checked.append(obj)
        if self.mesh is not None and (len(checked) != 1 or checked[0].mesh is not self.mesh):
            raise SceneError(f"{self.source}: give mesh or objects, not both")
        object.__setattr__(self, "objects", tuple(checked))
        object.__setattr__(self, "mesh", checked[0].mesh if len(checked) == 1 else None)
        try:
            material = checked_material(self.material, "material")
            render = RenderSettings(**S.check_table(dataclasses.asdict(self.render), RENDER_FIELDS, "render"))
            cam = {k: v for k, v in dataclasses.asdict(self.camera).items() if v is not None and k != "framing"}
            camera = Camera(**S.check_table(cam, CAMERA_FIELDS, "camera"), framing=self.camera.framing)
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
        return _wired("load_scene")(path)

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>", base_dir: str = ".") -> "Scene":
        """A scene from a scene file's tables, already parsed; mesh paths are relative to ``base_dir``."""
        return _wired("scene_from_dict")(data, source, base_dir)

    @classmethod
    def from_mesh(cls, mesh: Mesh | str | os.PathLike, normals: str = "auto", crease="auto",
                  **overrides) -> "Scene":
        """The default scene: framing camera, default material, ambient + a point light by the eye.

        A file of several geometries, or with its own materials, colours or
        textures, gives one object per geometry with what the file says."""
        if isinstance(mesh, Mesh):
            objects = (Object(mesh),)
        else:
            objects = _wired("mesh_file_objects")(mesh, normals=normals, crease=crease)
        bounds = bounds_of(objects)
        render = overrides.pop("render", RenderSettings())
        camera = overrides.pop("camera", None) or default_camera(bounds, render)
        lights = overrides.pop("lights", None)
        file_lights = () if isinstance(mesh, Mesh) else _wired("mesh_file_lights")(mesh)
        if lights is None and file_lights:
            lights = (AmbientLight(),) + tuple(file_lights)
            overrides.setdefault("lights_note", file_lights_note(len(file_lights)))
        elif lights is None:
            lights = default_lights(bounds, camera)
        elif file_lights:
            overrides.setdefault("lights_note", f"the scene's own (the file's {len(file_lights)} "
                                                "KHR_lights_punctual lights are not used)")
        return cls(objects=objects, camera=camera, lights=tuple(lights), render=render,
                   source=objects[0].mesh.source, **overrides)

    def material_of(self, obj: Object) -> Material:
        """The object's material (the scene's when it has none), its colours as the lighting uses them:
        an sRGB-coded material's decoded where the scene manages colour, else as stored."""
        m = obj.material if obj.material is not None else self.material
        return linear_material(m) if self.srgb and m.color_space == "srgb" else m

    @cached_property
    def srgb(self) -> bool:
        """Whether colour is managed: ``render.srgb`` where it is set, else whether an object's format
        defines a linear workflow (a glTF file's)."""
        if self.render.srgb is not None:
            return self.render.srgb
        return any(o.linear_workflow for o in self.objects)

    @cached_property
    def bounds(self) -> Bounds:
        """The bounding sphere of every object: the one mesh's own for a one-object scene."""
        return bounds_of(self.objects)

    @property
    def n_faces(self) -> int:
        """The faces drawn, every instance counted."""
        return sum(o.n_faces for o in self.objects)

    @cached_property
    def merged_mesh(self) -> Mesh:
        """Every object's mesh as one, instances expanded (the mesh itself for one uninstanced object):
        for overlays, picking and counts, which see the scene as one surface; drawing keeps the objects apart."""
        return merge_meshes([o.world_mesh for o in self.objects], self.source)

    def _repr_png_(self) -> bytes:
        """Jupyter's inline picture of the scene: rendered headless, its longer side at most 320 pixels,
        through one renderer the kernel keeps (``shadeview.notebook.inline_png``)."""
        return _wired("inline_png")(self)

    def with_illumination(self, illumination: str | None) -> "Scene":
        """Every material's illumination model set to ``illumination`` (``--illumination``, the viewer's
        key; None keeps each one's): the scene's material and each object's own."""
        if illumination is None:
            return self
        if illumination not in ILLUMINATIONS:
            raise ValueError(f"illumination {illumination!r}: expected one of {', '.join(ILLUMINATIONS)}")
        set_ = lambda m: m if m is None else dataclasses.replace(m, illumination=illumination)  # noqa: E731
        return self.replace(material=set_(self.material),
                            objects=tuple(dataclasses.replace(o, material=set_(o.material)) for o in self.objects))

    @property
    def illuminations(self) -> tuple[str, ...]:
        """The illumination models the scene's objects are drawn with, each once, in order (the status line's)."""
        seen = dict.fromkeys(self.material_of(o).illumination for o in self.objects)
        return tuple(seen)

    def with_overrides(self, *, shading=None, width=None, height=None, samples=None) -> "Scene":
        """The command line's overrides (None keeps the scene's): a ``replace`` of the render settings."""
        r = self.render
        return self.replace(render=dataclasses.replace(
            r, shading=shading or r.shading, width=width or r.width, height=height or r.height,
            samples=samples or r.samples))
