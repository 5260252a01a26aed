"""shadeview: flat, Gouraud and Phong shading of triangle meshes, exact and headless.

``import shadeview`` needs no GL: ``Renderer`` and ``Frame`` are loaded on first
use (PEP 562), so a process that only loads meshes, reads scenes or plans a
batch never imports moderngl or glfw.
"""

from shadeview.core.errors import BackendError, MeshError, SceneError, ShaderError, ShadeviewError
from shadeview.io.loaders import load_mesh
from shadeview.model.mesh import Mesh
from shadeview.model.primitives import make_primitive
from shadeview.model.scene import (AmbientLight, Camera, DirectionalLight, Material, Object, PointLight, RenderSettings,
    Scene, SpotLight)

from shadeview import _moved
from shadeview.io import scene_file as _scene_file
from shadeview.model import scene as _scene


def _inline_png(scene) -> bytes:
    from shadeview.notebook import inline_png  # GL is loaded by the first picture, never by `import shadeview`

    return inline_png(scene)


# The data model never imports upward: the file readers and the notebook's picture reach it from here.
_scene.wire(load_scene=_scene_file.load_scene, scene_from_dict=_scene_file.scene_from_dict,
            mesh_file_objects=_scene_file.mesh_file_objects, mesh_file_lights=_scene_file.mesh_file_lights,
            inline_png=_inline_png)

_moved.install()  # shadeview.renderer, shadeview.loaders, ...: the old paths, with a DeprecationWarning

from shadeview.core.version import __version__  # noqa: E402,F401  (the public name)

__all__ = [
    "AmbientLight", "BackendError", "Camera", "DirectionalLight", "Frame", "Material", "Mesh", "MeshError", "Object",
    "PointLight", "RenderSettings", "Renderer", "Scene", "SceneError", "ShaderError", "ShadeviewError",
    "SpotLight", "load_mesh", "make_primitive",
]

_NEEDS_GL = {"Frame": "gpu.renderer", "Renderer": "gpu.renderer"}  # name: the module that holds it
# Submodules a notebook reaches as shadeview.notebook.view(...) after a bare `import shadeview`.
_SUBMODULES = {"notebook": "notebook", "slides": "lesson.slides"}


def __getattr__(name: str):
    from importlib import import_module

    if name in _SUBMODULES:
        value = import_module(f".{_SUBMODULES[name]}", __name__)
        globals()[name] = value
        return value
    module = _NEEDS_GL.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value  # loaded once: later lookups never come back here
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | set(_SUBMODULES))
