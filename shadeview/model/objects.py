"""A scene's objects: a mesh with its material and pictures, maybe instanced, and where objects lie in the
world (their boxes and bounding spheres, one or many). Pure Python and numpy; no GL.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from shadeview.model.materials import Material
from shadeview.model.mesh import Mesh, instanced_mesh
from shadeview.model.texture import MaterialMaps, Texture


@dataclass(frozen=True, eq=False)
class Object:
    """One mesh of a scene, in world coordinates, with its own material (None: the
    scene's) and optionally a diffuse texture, which needs the mesh's ``uvs``."""

    mesh: Mesh
    material: Material | None = None
    name: str = ""
    texture: Texture | None = None
    # A tangent-space normal map (linear RGB, n = 2·texel − 1, glTF's convention), read by Phong
    # shading alone, and its scale (glTF normalTexture.scale: the x and y of n are multiplied by it).
    normal_map: Texture | None = None
    normal_scale: float = 1.0
    # The emission's picture (glTF emissiveTexture, sRGB like a colour): E = ke · texel, per pixel.
    emission_map: Texture | None = None
    # The file's format defines a linear workflow (glTF: linear lighting, sRGB output), which a scene
    # that leaves render.srgb unset follows.
    linear_workflow: bool = False
    # (N, 4, 4) model matrices (column vectors), float64: the mesh is then in its own frame and drawn
    # once per matrix, in one draw call (glTF EXT_mesh_gpu_instancing); None: the mesh is in the world.
    instances: np.ndarray | None = None
    # glTF's metallic-roughness and occlusion pictures (texture.MaterialMaps), read by illumination "pbr".
    material_maps: MaterialMaps | None = None

    @property
    def n_instances(self) -> int:
        return 1 if self.instances is None else len(self.instances)

    @property
    def n_faces(self) -> int:
        """The faces drawn: the mesh's, once per instance."""
        return self.mesh.n_faces * self.n_instances

    @cached_property
    def extent(self) -> "Extent":
        """Where the object lies in the world: its mesh's box and sphere, or every instance's."""
        m = self.mesh
        if self.instances is None:
            return Extent(m.bounds, m.center, m.radius)
        return instanced_extent(m, self.instances)

    @property
    def bounds(self) -> "Bounds":
        return Bounds(self.extent.center, self.extent.radius)

    @cached_property
    def spheres(self) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) centres and (N,) radii of a sphere round each instance (the mesh's own for none): the
        mesh's sphere moved by the matrix and grown by its largest stretch."""
        m = self.mesh
        if self.instances is None:
            return m.center[None], np.array([m.radius])
        linear = self.instances[:, :3, :3]
        return linear @ m.center + self.instances[:, :3, 3], np.linalg.norm(linear, ord=2, axis=(1, 2)) * m.radius

    @cached_property
    def world_mesh(self) -> Mesh:
        """The mesh as the world sees it: itself, or a copy per instance merged into one (overlays, counts)."""
        if self.instances is None:
            return self.mesh
        return instanced_mesh(self.mesh, self.instances, self.mesh.source)


class Bounds(NamedTuple):
    """A bounding sphere: what framing, near/far fitting and culling need of a mesh or a scene."""

    center: np.ndarray
    radius: float


class Extent(NamedTuple):
    """An object's box (2, 3) and a sphere about the box's centre that holds it, in the world."""

    box: np.ndarray
    center: np.ndarray
    radius: float


def instanced_extent(mesh: Mesh, instances: np.ndarray) -> Extent:
    """The box of every instance's transformed box, and a sphere about its centre: the smaller of one
    reaching round each instance's sphere (the mesh's, moved and grown by the matrix's largest stretch)
    and one reaching the box's farthest corner. No pass over the vertices."""
    lo, hi = mesh.bounds
    corners = np.array(np.meshgrid(*zip(lo, hi), indexing="ij")).reshape(3, -1).T  # (8, 3)
    linear, shift = instances[:, :3, :3], instances[:, :3, 3]
    moved = np.einsum("nij,kj->nki", linear, corners) + shift[:, None]
    box = np.array([moved.min(axis=(0, 1)), moved.max(axis=(0, 1))])
    center = box.mean(axis=0)
    stretch = np.linalg.norm(linear, ord=2, axis=(1, 2))  # as Object.spheres
    around = np.linalg.norm(linear @ mesh.center + shift - center, axis=1) + stretch * mesh.radius
    corner = float(np.linalg.norm(np.maximum(np.abs(box[0] - center), np.abs(box[1] - center))))
    return Extent(box, center, max(min(float(around.max()), corner), 1e-300))



def bounds_of(objects) -> Bounds:
    """The bounding sphere of the objects, in the world (instances counted): the one object's own for one."""
    if len(objects) == 1:
        return objects[0].bounds
    return merged_bounds([o.extent for o in objects])


def merged_bounds(extents) -> Bounds:
    """A sphere about the joint bounding box centre of ``extents`` (meshes, or objects' ``Extent``) that
    holds every one of them.

    Each is held by two spheres about that centre, both without a pass over
    its vertices: one reaching round its own bounding sphere, one reaching its
    box's farthest corner; the smaller counts. The corner one is exact for the
    six faces of a box stored as six parts, where the first is 1.4 times too big."""
    boxes = np.array([e.box if isinstance(e, Extent) else e.bounds for e in extents])  # (M, 2, 3)
    center = (boxes[:, 0].min(axis=0) + boxes[:, 1].max(axis=0)) / 2
    around = np.array([np.linalg.norm(e.center - center) + e.radius for e in extents])
    far = np.maximum(np.abs(boxes[:, 0] - center), np.abs(boxes[:, 1] - center))  # the farthest corner, per axis
    corner = np.sqrt((far**2).sum(axis=1))
    return Bounds(center, float(np.minimum(around, corner).max()))
