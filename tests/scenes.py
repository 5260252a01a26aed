"""Scenes the GL tests share: one per light type, and mixed ones."""

from __future__ import annotations

from shadeview import (AmbientLight, Camera, DirectionalLight, Material, PointLight, RenderSettings, Scene,
                       SpotLight, make_primitive)

MATERIAL = Material(ka=(0.2, 0.15, 0.1), kd=(0.7, 0.5, 0.3), ks=(0.5, 0.5, 0.6), shininess=24)
CAMERA = Camera(eye=(0.6, 0.8, 3.4), target=(0, 0, 0), up=(0, 1, 0), fov=40)

LIGHT_SETS = {
    "ambient": (AmbientLight((0.9, 0.8, 0.7)),),
    "directional": (AmbientLight(0.1), DirectionalLight((-1.0, -0.7, -1.2), (0.9, 1.0, 0.8))),
    "point": (AmbientLight(0.1), PointLight((2.0, 2.0, 3.0), (1.0, 0.9, 0.8), attenuation=(0.5, 0.1, 0.05))),
    "spot_smooth": (
        AmbientLight(0.05),
        SpotLight((0.5, 2.5, 2.5), (-0.2, -1.0, -1.0), (1.5, 1.5, 1.5), cutoff=25, inner=12, exponent=2),
    ),
    "spot_hard": (SpotLight((0.0, 0.3, 3.0), (0.0, 0.0, -1.0), 1.2, cutoff=18, exponent=0),),
    # c = 1 with linear and quadratic terms: the shader's "constant is one" branch.
    "point_unit_constant": (AmbientLight(0.1), PointLight((1.5, 2.0, 2.5), 1.4, attenuation=(1.0, 0.15, 0.05))),
    "mixed": (
        AmbientLight(0.08),
        DirectionalLight((1.0, -0.3, -1.0), (0.3, 0.4, 0.5)),
        PointLight((-2.0, 1.5, 2.5), (0.8, 0.6, 0.4)),
        PointLight((2.0, -1.0, 2.0), (0.2, 0.5, 0.7), attenuation=(1.0, 0.2, 0.0)),
        SpotLight((0.0, 3.0, 1.0), (0.0, -1.0, -0.3), (0.9, 0.9, 0.6), cutoff=35, inner=20, exponent=4,
                  attenuation=(0.8, 0.0, 0.1)),
    ),
}


def sphere_scene(lights="mixed", subdivisions=2, size=(96, 96), normals="exact", **material) -> Scene:
    mesh = make_primitive("icosphere", subdivisions=subdivisions, normals=normals)
    mat = Material(**{**MATERIAL.__dict__, **material})
    return Scene(mesh=mesh, material=mat, lights=LIGHT_SETS[lights], camera=CAMERA,
                 render=RenderSettings(width=size[0], height=size[1]))
