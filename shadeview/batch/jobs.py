"""Jobs of a manifest: their deterministic order, file names, scenes and camera metadata."""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

from ..camera import opencv_extrinsics, opencv_intrinsics, orbit_eyes
from ..view import view_for
from ..scene import Camera, Scene
from .manifest import Manifest


@dataclass(frozen=True)
class Job:
    index: int
    shading: str
    orbit: int | None  # which camera of the orbit, None without an orbit axis
    lights: int | None  # which light set, None without a lights axis

    @property
    def stem(self) -> str:
        parts = [f"{self.index:05d}", self.shading]
        if self.orbit is not None:
            parts.append(f"orbit{self.orbit:03d}")
        if self.lights is not None:
            parts.append(f"lights{self.lights:02d}")
        return "_".join(parts)

    def files(self, manifest: Manifest) -> dict[str, str]:
        names = {}
        for kind in manifest.outputs:
            suffix = manifest.format if kind == "color" else "npy"
            names[kind] = f"{self.stem}.{suffix}" if kind == "color" else f"{self.stem}_{kind}.npy"
        return names


def expand(manifest: Manifest, base: Scene) -> list[Job]:
    """Every combination of the sweep's axes, shading varying slowest, then orbit, then lights."""
    shadings = manifest.shadings or (base.render.shading,)
    orbits = range(manifest.orbit_count) if manifest.orbit_count else [None]
    lights = range(len(manifest.light_sets)) if manifest.light_sets else [None]
    return [Job(i, s, o, l) for i, (s, o, l) in enumerate(itertools.product(shadings, orbits, lights))]


def job_scene(manifest: Manifest, base: Scene, job: Job) -> Scene:
    scene = base
    if job.orbit is not None:
        cam = base.camera
        eye = orbit_eyes(cam.eye, cam.target, cam.up, manifest.orbit_count, manifest.orbit_elevation)[job.orbit]
        scene = scene.replace(camera=Camera(eye=tuple(eye), target=cam.target, up=cam.up, fov=cam.fov,
                                            near=cam.near, far=cam.far))
    if job.lights is not None:
        scene = scene.replace(lights=manifest.light_sets[job.lights])
    return scene.replace(render=dataclasses.replace(scene.render, shading=job.shading))


def job_key(manifest: Manifest, scene: Scene, job: Job) -> str:
    """A digest of everything that decides a job's files: a record with another key is stale."""
    import hashlib
    import json
    import os

    source = []
    for mesh in (o.mesh for o in scene.objects):
        try:
            st = os.stat(mesh.source)
            source += [mesh.source, st.st_size, st.st_mtime_ns]
        except OSError:  # a primitive
            source += [mesh.source]
    mesh = scene.objects[0].mesh
    payload = {**metadata(manifest, scene, job), "material": dataclasses.asdict(scene.material),
               "render": dataclasses.asdict(scene.render), "mesh": source, "normals": mesh.normals,
               "format": manifest.format}
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()[:16]


def metadata(manifest: Manifest, scene: Scene, job: Job) -> dict:
    """One line of index.jsonl: the job's parameters, files, matrices and lights, in world coordinates."""
    w, h = scene.render.width, scene.render.height
    view = view_for(scene, w, h)
    world_view = view.world_view
    cam = scene.camera
    return {
        "index": job.index, "shading": job.shading, "orbit": job.orbit, "lights_set": job.lights,
        "width": w, "height": h, "files": job.files(manifest),
        "camera": {"eye": list(cam.eye), "target": list(cam.target), "up": list(cam.up), "fov": cam.fov,
                   "near": view.near, "far": view.far},
        "gl_view": world_view.tolist(), "gl_projection": view.projection.tolist(),
        "K": opencv_intrinsics(cam.fov, w, h).tolist(), "Rt": opencv_extrinsics(world_view).tolist(),
        "lights": [dataclasses.asdict(l) for l in scene.lights],
        "depth": "eye-space z along the optical axis (OpenCV's Z), 0 off the mesh",
        "normal": "unit world-space shading normal, 0 off the mesh",
    }
