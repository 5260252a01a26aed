"""pyrender side of benchmarks/whole_process.py: what a user's script does to get one PNG.

    PYOPENGL_PLATFORM=osmesa python pyrender_render.py MESH OUT.png WIDTH HEIGHT

Load the mesh with trimesh (as pyrender's own examples do), frame it as
shadeview's default scene does (a 45° camera on a three-quarter view, an
ambient light and a point light at the eye), render one frame offscreen and
save it with Pillow. Run under pyrender's own venv, never shadeview's.
"""

import sys

import numpy as np
import pyrender
import trimesh
from PIL import Image


def main() -> None:
    path, out, w, h = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    mesh = trimesh.load(path, force="mesh")
    scene = pyrender.Scene(bg_color=(0.0, 0.0, 0.0, 1.0), ambient_light=(0.06, 0.06, 0.06))
    scene.add(pyrender.Mesh.from_trimesh(mesh, smooth=True))
    center = mesh.bounds.mean(axis=0)
    radius = float(np.linalg.norm(mesh.vertices - center, axis=1).max())
    view = np.array([0.35, 0.25, 1.0]) / np.linalg.norm([0.35, 0.25, 1.0])
    eye = center + view * radius / np.sin(np.radians(22.5)) * 1.1
    z = (eye - center) / np.linalg.norm(eye - center)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    pose[:3, 3] = eye
    scene.add(pyrender.PerspectiveCamera(yfov=np.radians(45.0), aspectRatio=w / h), pose=pose)
    scene.add(pyrender.PointLight(intensity=float(np.sum((eye - center) ** 2))), pose=pose)
    color, _depth = pyrender.OffscreenRenderer(w, h).render(scene)
    Image.fromarray(color).save(out)


if __name__ == "__main__":
    main()
