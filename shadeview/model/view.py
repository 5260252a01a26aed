"""The view of a frame as float64 matrices: camera, projection, near and far.

GL-free maths, shared by the renderer, the batch metadata, the viewer and
the benchmarks. Positions are relative to the scene's centre (``origin``),
which keeps float32 exact on the GPU for a scene far from the world origin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shadeview.model.camera import fit_near_far, frame_sphere, look_at, orthographic, perspective
from shadeview.model.scene import Scene


@dataclass(frozen=True)
class View:
    """Float64 matrices of one frame, with positions relative to ``origin``."""

    origin: np.ndarray
    view: np.ndarray  # world-relative -> eye
    projection: np.ndarray
    near: float
    far: float

    @property
    def mvp(self) -> np.ndarray:
        return self.projection @ self.view

    @property
    def world_view(self) -> np.ndarray:
        """The world-to-eye matrix for absolute world coordinates."""
        t = np.eye(4)
        t[:3, 3] = -self.origin
        return self.view @ t


def view_for(scene: Scene, width: int, height: int, ortho: bool = False) -> View:
    """The camera of ``scene`` as float64 matrices, near/far fitted when not given.

    ``ortho`` projects orthographically; the view is as tall at the target as the
    perspective one, so toggling keeps the object's size there.
    """
    cam = scene.camera
    origin, radius = scene.bounds
    eye = np.subtract(cam.eye, origin)
    if cam.framing:  # the default camera: keep its direction, fit its distance to this frame's aspect
        eye = frame_sphere(np.subtract(cam.target, origin), radius, cam.fov, width / height,
                           eye - np.subtract(cam.target, origin))
    view = look_at(eye, np.subtract(cam.target, origin), cam.up)
    near, far = fit_near_far(view, np.zeros(3), radius)
    if cam.near is not None and cam.far is None:
        far = max(far, cam.near * 1.0001)
    if cam.far is not None and cam.near is None:
        near = min(near, cam.far * 0.5)
    near = cam.near if cam.near is not None else near
    far = cam.far if cam.far is not None else far
    if cam.ortho_half_height is not None:
        return _ortho_camera_view(cam, origin, view, radius, width / height)
    if ortho:
        distance = float(np.linalg.norm(eye - np.subtract(cam.target, origin)))
        depth = -view[2, 3]  # of the mesh centre, which is the origin of these coordinates
        # No perspective divide, so nothing forces near > 0: an eye inside the mesh still sees all of it.
        near, far = (depth - radius) * 1.01 - 1e-9, (depth + radius) * 1.01 + 1e-9
        half = math.tan(math.radians(cam.fov) / 2.0) * distance
        return View(origin, view, orthographic(half, width / height, near, far), near, far)
    return View(origin, view, perspective(cam.fov, width / height, near, far), near, far)


def _ortho_camera_view(cam, origin: np.ndarray, view: np.ndarray, radius: float, aspect: float) -> View:
    """An orthographic camera's view (a glTF file's): its own half height, its planes where it gives them,
    else fitted around the scene as the orthographic toggle fits them."""
    depth = -view[2, 3]
    near = cam.near if cam.near is not None else (depth - radius) * 1.01 - 1e-9
    far = cam.far if cam.far is not None else max((depth + radius) * 1.01 + 1e-9, near + 1e-9)
    return View(origin, view, orthographic(cam.ortho_half_height, aspect, near, far), near, far)
