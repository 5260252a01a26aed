"""shadeview: flat, Gouraud and Phong shading of triangle meshes, exact and headless.

``import shadeview`` needs no GL: ``Renderer`` and ``Frame`` are loaded on first
use (PEP 562), so a process that only loads meshes, reads scenes or plans a
batch never imports moderngl or glfw.
"""

from .errors import BackendError, MeshError, SceneError, ShaderError, ShadeviewError
from .loaders import load_mesh
from .mesh import Mesh
from .primitives import make_primitive
from .scene import (AmbientLight, Camera, DirectionalLight, Material, Object, PointLight, RenderSettings, Scene,
                    SpotLight)

__version__ = "0.1.0"

__all__ = [
    "AmbientLight", "BackendError", "Camera", "DirectionalLight", "Frame", "Material", "Mesh", "MeshError", "Object",
    "PointLight", "RenderSettings", "Renderer", "Scene", "SceneError", "ShaderError", "ShadeviewError",
    "SpotLight", "load_mesh", "make_primitive",
]

_NEEDS_GL = {"Frame": "renderer", "Renderer": "renderer"}  # name: the module that holds it
# Submodules a notebook reaches as shadeview.notebook.view(...) after a bare `import shadeview`.
_SUBMODULES = ("notebook", "slides")


def __getattr__(name: str):
    from importlib import import_module

    if name in _SUBMODULES:
        value = import_module(f".{name}", __name__)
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
