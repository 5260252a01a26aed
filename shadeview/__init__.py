"""shadeview: flat, Gouraud and Phong shading of triangle meshes, exact and headless."""

from .errors import BackendError, MeshError, SceneError, ShaderError, ShadeviewError
from .loaders import load_mesh
from .mesh import Mesh
from .primitives import make_primitive
from .renderer import Frame, Renderer
from .scene import (AmbientLight, Camera, DirectionalLight, Material, Object, PointLight, RenderSettings, Scene,
                    SpotLight)

__version__ = "0.1.0"

__all__ = [
    "AmbientLight", "BackendError", "Camera", "DirectionalLight", "Frame", "Material", "Mesh", "MeshError", "Object",
    "PointLight", "RenderSettings", "Renderer", "Scene", "SceneError", "ShaderError", "ShadeviewError",
    "SpotLight", "load_mesh", "make_primitive",
]
