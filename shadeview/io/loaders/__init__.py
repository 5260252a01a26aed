"""Mesh files into Parts: the checks every file gets, then the reader its suffix picks. No GL.

One module per format: binary PLY (``ply``) and STL (``stl``), the plainest
OBJ (``obj``) and ASCII OFF (``off``) are read straight into numpy, a tenth of
trimesh's time, and return None for anything else; glTF is read directly by
its package (``gltf``: its document's checks, buffers, scene and materials);
what is left goes through trimesh (``trimesh_scene``), which reads the rest and
words the errors for broken files, with MTL's map options (``mtl``) and the
material mapping (``materials``) beside it. Every reader hands over
``records.RawPart``s, which ``part_of`` makes Parts.
"""

from __future__ import annotations

import mmap
import os
from typing import TYPE_CHECKING

from shadeview.core.errors import MeshError
from shadeview.core.files import check_no_loop, check_regular
from shadeview.core.memory import small_pages
from shadeview.model.mesh import Mesh, Part, checked_instances, instanced_mesh, limit, merge_meshes

if TYPE_CHECKING:  # the readers import it with the first file they read (see read_fast)
    from shadeview.io.loaders.records import RawPart

SUFFIXES = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")
# A limit that turns an out-of-memory kill into a clear error (README: "Limits").
DEFAULT_MAX_FILE_BYTES = 2 << 30
# Files' edges that bend past this many degrees stay sharp (README, "Crease normals").
DEFAULT_CREASE = 60.0
# The crease pass sorts every edge: 1.7 s for 1.3M faces, on top of 0.5 s of
# normals. Past this many faces the default is smooth; an explicit crease still applies.
CREASE_MAX_FACES = 500_000


def crease_for(n_faces: int, crease) -> float | None:
    """The crease angle a load uses: ``"auto"`` is DEFAULT_CREASE below CREASE_MAX_FACES, else none."""
    if crease == "auto":
        return DEFAULT_CREASE if n_faces <= CREASE_MAX_FACES else None
    return None if crease is None else float(crease)


def load_mesh(path: str | os.PathLike, normals: str = "auto", crease="auto") -> Mesh:
    """Read any mesh trimesh reads as one mesh, its geometries merged (``load_parts`` keeps them apart).

    ``normals = "auto"``: the file's own normals when it has them, else corner-angle
    normals split at ``crease`` degrees (``"auto"``: DEFAULT_CREASE; None: smooth)."""
    parts = load_parts(path, normals, crease)
    return merge_meshes([p.mesh if p.instances is None else instanced_mesh(p.mesh, p.instances, os.fspath(path))
                         for p in parts], os.fspath(path))


def load_parts(path: str | os.PathLike, normals: str = "auto", crease="auto") -> list[Part]:
    """The geometries of a mesh file, each with its node's transform, its material, colours and texture."""
    src = os.fspath(path)
    _check_file(src)
    # Binary PLY and STL straight into numpy (a tenth of trimesh's time); anything else through trimesh.
    fast = read_fast(src)
    if fast is not None:
        mesh = Mesh.from_arrays(fast.positions, fast.faces, normals=normals, file_normals=fast.normals, source=src,
                                copy=False, colors=fast.colors, crease=crease_for(len(fast.faces), crease),
                                color_space="srgb")
        _refuse_empty([Part(mesh)], src)
        return [Part(mesh)]
    if src.lower().endswith((".gltf", ".glb")):
        from shadeview.io.loaders.gltf import read_parts  # glTF read directly: trimesh drops much of what it holds
    else:  # Imported only here, where a file needs it: importing trimesh costs about 0.3 s (see trimesh_scene).
        from shadeview.io.loaders.trimesh_scene import read_parts

    # glTF defines linear lighting, linear COLOR_0 and sRGB output; PLY, OFF and OBJ colours are sRGB-coded.
    gltf = src.lower().endswith((".gltf", ".glb"))
    parts = [part_of(raw, src, normals, crease, gltf) for raw in read_parts(src)]
    _refuse_empty(parts, src)
    return parts


def part_of(raw: RawPart, src: str, normals: str, crease, linear: bool) -> Part:
    """The Part of a reader's RawPart: its arrays checked into a Mesh (``linear``: its colours are linear,
    and the format defines a linear workflow), its instances checked, its appearance as the reader made it."""
    mesh = Mesh.from_arrays(raw.positions, raw.faces, normals=normals, file_normals=raw.normals, source=src,
                            colors=raw.colors, uvs=raw.uvs, crease=crease_for(len(raw.faces), crease),
                            tangents=raw.tangents, color_space="linear" if linear else "srgb", uvs2=raw.uvs2)
    instances = None if raw.instances is None else checked_instances(raw.instances, mesh.n_faces, src)
    look = raw.appearance
    return Part(mesh, look.material, look.texture, raw.name, look.normal_map, look.normal_scale, look.emission_map,
                linear_workflow=linear, instances=instances, file_keys=look.file_keys,
                material_maps=look.material_maps)


def file_cameras(path: str | os.PathLike) -> list[tuple]:
    """The cameras a mesh file places (glTF's, on its nodes), as ``gltf.scene.FileCamera``s (eye, target, up,
    fov in degrees, near, far, and an orthographic one's half height); [] for formats that hold none."""
    src = os.fspath(path)
    _check_file(src)
    if not src.lower().endswith((".gltf", ".glb")):
        return []
    from shadeview.io.loaders.gltf import read_cameras

    return read_cameras(src)


def file_lights(path: str | os.PathLike) -> list:
    """The lights a mesh file places (glTF's KHR_lights_punctual, on its nodes), in world coordinates; [] for
    formats that hold none."""
    src = os.fspath(path)
    _check_file(src)
    if not src.lower().endswith((".gltf", ".glb")):
        return []
    from shadeview.io.loaders.gltf import read_lights

    return read_lights(src)


def read_fast(path: str) -> RawPart | None:
    """The RawPart (positions float64, faces int64, stored vertex normals and vertex colours or None) of a
    file a format module reads itself, or None."""
    suffix = os.path.splitext(path)[1].lower()
    if suffix not in (".ply", ".stl", ".obj", ".off"):
        return None
    # The format modules are imported with the first file to read, not with shadeview: importing them
    # costs about 8 ms, which ``shadeview --version`` (timed in benchmarks/whole_process.md) would pay.
    from shadeview.io.loaders import obj, off, ply, stl

    try:
        with small_pages():
            if suffix in (".obj", ".off"):
                with open(path, "rb") as fh:
                    data = fh.read()
                if suffix == ".off":  # here for its colours, which trimesh drops
                    return off.read_off(data)
                return obj.read_plain_obj(data)
            with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
                return ply.read_binary_ply(data) if suffix == ".ply" else stl.read_binary_stl(data)
    except (OSError, ValueError, KeyError, IndexError, BufferError, ply.StripError):  # odd or broken: trimesh words it
        return None


def _check_file(src: str) -> None:
    """Refuse, in one line, a path that is no readable mesh file of a known format within the size limit."""
    check_no_loop(src)  # first: a loop of symbolic links is no "no such file"
    if not os.path.exists(src):
        raise MeshError(f"{src}: no such file")
    if os.path.isdir(src):
        raise MeshError(f"{src}: is a directory, not a mesh file")
    check_regular(src)  # a FIFO or a device: its read would wait for ever
    if not os.access(src, os.R_OK):
        raise MeshError(f"{src}: permission denied")
    size = os.path.getsize(src)
    if size == 0:
        raise MeshError(f"{src}: the file is empty")
    cap = limit("SHADEVIEW_MAX_MESH_BYTES", DEFAULT_MAX_FILE_BYTES)
    if size > cap:
        raise MeshError(f"{src}: {size:,} bytes exceed the limit of {cap:,} (SHADEVIEW_MAX_MESH_BYTES)")
    suffix = os.path.splitext(src)[1].lower()
    if suffix not in SUFFIXES:
        raise MeshError(f"{src}: unsupported mesh format {suffix or '(no suffix)'}; expected one of {' '.join(SUFFIXES)}")


def _refuse_empty(parts: list[Part], src: str) -> None:
    if not any(p.mesh.face_ok.any() for p in parts):
        n = sum(p.mesh.n_faces * (1 if p.instances is None else len(p.instances)) for p in parts)
        raise MeshError(f"{src}: all {n:,} faces have zero area, so there is nothing to show")
