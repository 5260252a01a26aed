"""Triangle meshes on the host: loading through trimesh, validation, normals.

Positions stay float64 here; the renderer decides what goes to the GPU.
No GL import, so everything in this module is testable without a context.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import MeshError, warn
from .normals import (WEIGHTINGS, face_pass, mesh_normals, signed_volume, small_pages, surface, unitize_file_normals,
                      weld_index)

NORMAL_MODES = ("auto",) + WEIGHTINGS + ("file", "exact")
SUFFIXES = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")
# Limits that turn an out-of-memory kill into a clear error (README: "Limits").
# A face costs about 100 bytes of peak host memory while it loads (benchmarks/large_scan.md) and 100 on the GPU.
DEFAULT_MAX_FACES = 20_000_000
DEFAULT_MAX_FILE_BYTES = 2 << 30
_EDGE_BLOCK = 1 << 14  # faces a block of closed_and_consistent


def limit(name: str, default: int) -> int:
    """A size limit from the environment, read when it is used."""
    text = os.environ.get(name)
    if text is None:
        return default
    try:
        value = int(text.replace("_", ""))
    except ValueError:
        raise MeshError(f"{name}={text!r}: expected a whole number") from None
    if value < 1:
        raise MeshError(f"{name}={text!r}: must be at least 1")
    return value


def _vertex_array(values, shape, what: str, source: str, lo=None, hi=None) -> np.ndarray | None:
    """A per-vertex attribute checked where it enters: shape, finite, in range."""
    if values is None:
        return None
    a = np.array(values, dtype=np.float64)
    if a.shape != shape:
        raise MeshError(f"{source}: {what} must have shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise MeshError(f"{source}: NaN or Inf in the {what}")
    if (lo is not None and a.min() < lo) or (hi is not None and a.max() > hi):
        raise MeshError(f"{source}: {what} must lie in [{lo:g}, {hi:g}], got {a.min():g}..{a.max():g}")
    return a


def check_face_count(n: int, source: str) -> None:
    cap = limit("SHADEVIEW_MAX_FACES", DEFAULT_MAX_FACES)
    if n > cap:
        raise MeshError(f"{source}: {n:,} triangles exceed the limit of {cap:,} (SHADEVIEW_MAX_FACES)")


@dataclass(eq=False)
class Mesh:
    """An indexed triangle mesh with unit vertex and face normals (float64)."""

    positions: np.ndarray
    faces: np.ndarray
    vertex_normals: np.ndarray
    face_normals: np.ndarray
    face_ok: np.ndarray  # False for degenerate faces, which shade with a fallback normal
    source: str = "<array>"
    normals: str = "angle"
    colors: np.ndarray | None = None  # (V, 3) linear RGB in [0, 1] per vertex, or None
    uvs: np.ndarray | None = None  # (V, 2) texture coordinates (v = 0 at the image's bottom), or None

    @classmethod
    def from_arrays(
        cls,
        positions,
        faces,
        *,
        normals: str = "angle",
        file_normals=None,
        source: str = "<array>",
        copy: bool = True,
        colors=None,
        uvs=None,
        crease: float | None = None,
    ) -> "Mesh":
        """Validate raw arrays and compute normals with the chosen mode.

        ``file_normals`` carries the normals a file stored (mode ``file``) or the
        analytic ones of a primitive (mode ``exact``). ``copy=False`` keeps arrays
        that are already float64 and int64 instead of copying them: for a loader
        handing over arrays nobody else holds (a 5M-face scan's are 190 MB).
        """
        p = np.array(positions, dtype=np.float64, copy=True if copy else None)
        f = np.asarray(faces)
        if p.ndim != 2 or p.shape[1] != 3:
            raise MeshError(f"{source}: positions must have shape (N, 3), got {p.shape}")
        if f.size == 0:
            raise MeshError(f"{source}: the mesh has no triangles (a point cloud, or faces the loader did not read)")
        if f.ndim != 2 or f.shape[1] != 3:
            raise MeshError(f"{source}: faces must have shape (F, 3), got {f.shape}")
        if not np.issubdtype(f.dtype, np.integer):
            raise MeshError(f"{source}: face indices must be integers, got {f.dtype}")
        check_face_count(len(f), source)
        f = f.astype(np.int64, copy=copy)
        if int(f.view(np.uint64).max()) >= len(p):  # one pass: a negative index reads as 2⁶³ or more
            raise MeshError(f"{source}: face index out of range (indices span {f.min()}..{f.max()}, {len(p)} vertices)")
        if not np.isfinite(p).all():
            raise MeshError(f"{source}: NaN or Inf in the vertex coordinates")
        if normals == "auto":  # the file's own normals when it has them, else corner angles with creases
            normals = "file" if file_normals is not None else "angle"
        known = {}  # what the pass over the faces found, for the mesh's cached properties
        if normals in WEIGHTINGS:
            s = surface(p, f, normals)
            vn, fn, ok = s.vertex, s.face, s.ok
            known = {"signed_volume": s.volume, "_welded": (s.welded_faces, len(p)), "_uses_every_vertex": s.all_used}
            if crease is not None and crease < 180.0:
                from .crease import crease_normals

                split = crease_normals(p, f, fn, ok, normals, crease, welded_faces=s.welded_faces, smooth_normals=vn)
                if split is not None:
                    known = {"signed_volume": s.volume}  # the same faces, but new vertices
                    origin_of, f, vn = split  # which of the file's vertices each new one copies
                    p = p[origin_of]
                    colors = None if colors is None else np.asarray(colors)[origin_of]
                    uvs = None if uvs is None else np.asarray(uvs)[origin_of]
        elif normals in ("file", "exact"):
            if file_normals is None:
                what = "stores no vertex normals" if normals == "file" else "has no analytic normals (exact is for primitives)"
                raise MeshError(f"{source}: normals = {normals!r} but the mesh {what}")
            fn_arr = np.asarray(file_normals, dtype=np.float64)
            if fn_arr.shape != p.shape:
                raise MeshError(f"{source}: {len(fn_arr)} stored normals for {len(p)} vertices")
            fn, ok, volume = face_pass(p, f)
            known = {"signed_volume": volume}
            vn = unitize_file_normals(fn_arr, lambda: mesh_normals(p, f, "angle")[0])
        else:
            raise MeshError(f"{source}: unknown normals mode {normals!r}; expected one of {', '.join(NORMAL_MODES)}")
        mesh = cls(p, f, vn, fn, ok, source=source, normals=normals,
                   colors=_vertex_array(colors, (len(p), 3), "vertex colours", source, 0.0, 1.0),
                   uvs=_vertex_array(uvs, (len(p), 2), "texture coordinates", source))
        mesh.__dict__.update(known)  # cached_property values, as if asked for already
        if mesh.signed_volume < 0 and mesh.is_closed:  # the volume first: it is the cheaper test
            # An inside-out file: every facet faces in. Turned round, it shades lit
            # from outside, and culling and two-sided lighting see it as closed.
            stored = file_normals
            if stored is not None and normals in ("file", "exact"):
                agree = np.einsum("ij,ij->", vn[f[:, 0]], fn)
                # Normals that face in with the old winding turn with it; outward ones stay.
                stored = -np.asarray(stored, dtype=np.float64) if agree > 0 else stored
            return cls.from_arrays(p, f[:, [0, 2, 1]], normals=normals, file_normals=stored, source=source,
                                   copy=False, colors=mesh.colors, uvs=mesh.uvs)
        return mesh

    def transformed(self, matrix) -> "Mesh":
        """The mesh under an affine 4×4 model matrix (column vectors), in float64.

        Normals follow the inverse transpose, so they stay perpendicular to the
        surface under non-uniform scale; a mirroring matrix also flips the
        winding, so facets keep facing outwards.
        """
        m = np.asarray(matrix, dtype=np.float64)
        if m.shape != (4, 4) or not np.isfinite(m).all():
            raise MeshError(f"{self.source}: the transform must be a finite 4x4 matrix")
        if not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0], rtol=0, atol=0):
            raise MeshError(f"{self.source}: the transform's last row must be [0, 0, 0, 1] (affine)")
        linear = m[:3, :3]
        det = float(np.linalg.det(linear))
        scale = float(np.abs(linear).max())
        if not abs(det) > 1e-12 * scale**3:
            raise MeshError(f"{self.source}: the transform is singular (determinant {det:.3g})")
        positions = self.positions @ linear.T + m[:3, 3]
        normals = self.vertex_normals @ np.linalg.inv(linear)  # (inv(A)^T n) for row vectors
        faces = self.faces[:, [0, 2, 1]] if det < 0 else self.faces
        out = Mesh.from_arrays(positions, faces, normals="file", file_normals=normals, source=self.source,
                               colors=self.colors, uvs=self.uvs)
        out.normals = self.normals  # still the mode they were made with, now transformed
        return out

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    @cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) float64: min and max corner of the axis-aligned box of the vertices the faces use."""
        p = self.referenced_positions
        # Column by column: numpy reduces an (N, 3) array down its rows several times slower.
        return np.array([[p[:, c].min() for c in range(3)], [p[:, c].max() for c in range(3)]])

    @cached_property
    def referenced_positions(self) -> np.ndarray:
        """The vertices some face uses: a stray vertex far away must not set the framing."""
        if self._uses_every_vertex:
            return self.positions
        used = np.zeros(len(self.positions), dtype=bool)
        used[self.faces.ravel()] = True
        return self.positions[used]

    @cached_property
    def _uses_every_vertex(self) -> bool:
        """Whether every vertex is some face's corner (the normals' pass may know already)."""
        used = np.zeros(len(self.positions), dtype=bool)
        used[self.faces.ravel()] = True
        return bool(used.all())

    @cached_property
    def signed_volume(self) -> float:
        """The volume the faces enclose, negative when they are wound inside out (meaningful when closed).

        In float64 about a vertex of the mesh; ``from_arrays`` has it from its pass over the faces."""
        return signed_volume(self.positions, self.faces)

    @cached_property
    def center(self) -> np.ndarray:
        """Centre of the bounding box: the origin that GPU positions are relative to."""
        return self.bounds.mean(axis=0)

    @cached_property
    def radius(self) -> float:
        """Radius of the bounding sphere centred on ``center`` (never zero)."""
        p, c = self.referenced_positions, self.center
        d2 = (p[:, 0] - c[0]) ** 2
        d2 += (p[:, 1] - c[1]) ** 2
        d2 += (p[:, 2] - c[2]) ** 2
        r = float(np.sqrt(d2.max()))
        return r if r > 0 else 1.0

    @cached_property
    def _welded(self) -> tuple[np.ndarray, int]:
        """The faces over vertices welded by exact position (seams and split corners joined), and a
        bound on those vertex ids; the faces themselves where no two vertices share a position.
        Shared by ``is_closed``; ``from_arrays`` has it from the normals' weld."""
        index = weld_index(self.positions)
        return (self.faces if index is None else index[self.faces]), len(self.positions)

    @cached_property
    def is_closed(self) -> bool:
        """True when every directed edge meets its reverse exactly once.

        That makes the surface closed and consistently wound, the only case where
        back-face culling cannot remove a visible face.
        """
        # Welded by position first: seams and split corners (a UV sphere's
        # meridian, a cube's 24 vertices) are not holes.
        return closed_and_consistent(*self._welded)


def closed_and_consistent(faces: np.ndarray, n: int) -> bool:
    """Whether every directed edge (a, b) of ``faces`` (vertex ids below ``n``) occurs once, and (b, a) once.

    Each edge is keyed min·n + max (at least 1 unless a loop), negated when it
    runs down (a > b), in blocks of faces whose temporaries stay in cache
    (whole-mesh temporaries cost more in fresh pages than the arithmetic).
    Closed and consistently wound means the negative keys are the positive ones
    negated, each once: so the keys sum to zero, which settles most open meshes
    before the one sort (numpy's vectorised sort: 0.25 s for the 15.7M edges of
    a 5M-face scan). A loop (a, a), the edge of a degenerate face, is its own
    reverse, so it must only be unique; it is set aside.
    """
    f = np.asarray(faces)
    n = np.int64(max(int(n), 1))
    total = 3 * len(f)
    aside = np.iinfo(np.int64).max  # a loop's place: past every key (n² < 2⁶³)
    with small_pages():
        keys = np.empty(total, np.int64)
        loops = []
        for start in range(0, len(f), _EDGE_BLOCK):
            a = np.asarray(f[start:start + _EDGE_BLOCK], dtype=np.int64)  # (m, 3): the faces' corners
            b = np.empty_like(a)  # the next corners: the edges a -> b (slices copy faster than a[:, [1, 2, 0]])
            b[:, :2] = a[:, 1:]
            b[:, 2] = a[:, 0]
            key = keys[3 * start:3 * start + a.size].reshape(a.shape)
            np.minimum(a, b, out=key)
            key *= n
            key += np.maximum(a, b)
            key *= 1 - 2 * (a > b)  # arithmetic: a masked np.negative runs slower
            same = a == b
            if same.any():
                loops.append(a[same])
                key[same] = aside
        if loops:
            looped = np.sort(np.concatenate(loops))
            if (looped[1:] == looped[:-1]).any():
                return False
        edges = total - sum(len(x) for x in loops)
        if edges % 2:
            return False
        with np.errstate(over="ignore"):
            if loops:
                keys[keys == aside] = 0
            if keys.sum() != 0:  # (integer sums wrap; a key and its negation still cancel)
                return False
        keys.sort()
        half = edges // 2
        down, up = keys[:half], keys[total - half:]  # the loops' zeros lie between
        if not (down[-1:] < 0).all() or not (up[:1] > 0).all():
            return False
        return bool(np.array_equal(-down[::-1], up) and not (up[1:] == up[:-1]).any())


@dataclass(eq=False)
class Part:
    """One geometry of a mesh file, in world coordinates: its mesh, the material
    keys the file sets (a dict of Material fields, or None), its diffuse texture."""

    mesh: Mesh
    material: dict | None = None
    texture: object = None  # a shadeview.texture.Texture, or None
    name: str = ""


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
    return merge_meshes([p.mesh for p in parts], os.fspath(path))


def merge_meshes(meshes, source: str) -> Mesh:
    """One mesh of several, their normals kept (the viewer's overlays, a file's geometries as one)."""
    if len(meshes) == 1:
        return meshes[0]
    offsets = np.cumsum([0] + [len(m.positions) for m in meshes])
    colors = [m.colors for m in meshes]
    return Mesh.from_arrays(np.concatenate([m.positions for m in meshes]),
                            np.concatenate([m.faces + o for m, o in zip(meshes, offsets)]),
                            normals="file", file_normals=np.concatenate([m.vertex_normals for m in meshes]),
                            source=source, colors=None if any(c is None for c in colors) else np.concatenate(colors))


def load_parts(path: str | os.PathLike, normals: str = "auto", crease="auto") -> list[Part]:
    """The geometries of a mesh file, each with its node's transform, its material, colours and texture."""
    src = os.fspath(path)
    if not os.path.exists(src):
        raise MeshError(f"{src}: no such file")
    if os.path.isdir(src):
        raise MeshError(f"{src}: is a directory, not a mesh file")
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
    from .readers import read_fast

    # Binary PLY and STL straight into numpy (a tenth of trimesh's time); anything else through trimesh.
    fast = read_fast(src)
    if fast is not None:
        positions, faces, stored, colors = fast
        mesh = Mesh.from_arrays(positions, faces, normals=normals, file_normals=stored, source=src, copy=False,
                                colors=colors, crease=crease_for(len(faces), crease))
        _refuse_empty([Part(mesh)], src)
        return [Part(mesh)]
    parts = [Part(Mesh.from_arrays(p, f, normals=normals, file_normals=n, source=src, colors=c, uvs=uv,
                                   crease=crease_for(len(f), crease)),
                  material, texture, name)
             for p, f, n, c, uv, material, texture, name in _read_parts(src)]
    _refuse_empty(parts, src)
    return parts


def _refuse_empty(parts: list[Part], src: str) -> None:
    if not any(p.mesh.face_ok.any() for p in parts):
        n = sum(p.mesh.n_faces for p in parts)
        raise MeshError(f"{src}: all {n:,} faces have zero area, so there is nothing to show")


def read_with_trimesh(src: str):
    """(positions, faces, stored normals or None) of every geometry of ``src``, merged, read by trimesh:
    the path every file takes that the fast readers decline (the benchmark and tests compare the two)."""
    parts = _read_parts(src)
    offsets = np.cumsum([0] + [len(p[0]) for p in parts])
    normals = [p[2] for p in parts]
    return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] + o for p, o in zip(parts, offsets)]),
            None if any(n is None for n in normals) else np.concatenate(normals))


def _read_parts(src: str):
    import trimesh  # deferred: importing trimesh costs ~0.3 s and pure-math users may not need it

    from .file_textures import hints_for

    suffix = os.path.splitext(src)[1].lower()
    document = None
    if suffix in (".gltf", ".glb"):
        from .gltf_check import check_gltf

        document = check_gltf(src)  # what trimesh would misread or refuse in its own words
    hints = hints_for(src, document)  # what trimesh drops: the textures' wrap modes, MTL map options
    # trimesh logs parse failures with tracebacks at WARNING; our error says it once.
    import logging

    logging.getLogger("trimesh").setLevel(logging.ERROR)
    copy = None
    if suffix == ".obj":
        from .polygons import triangulated_copy

        copy = triangulated_copy(src)  # concave polygons ear-clipped: trimesh would fan them
    try:
        if copy is None:
            scene = trimesh.load_scene(src, process=False, resolver=_resolver(src))
        else:
            with open(copy, "rb") as fh:  # a file object: the copy's name must not become the objects' names
                scene = trimesh.load_scene(fh, file_type="obj", process=False, resolver=_resolver(src))
    except Exception:  # trimesh raises many types for a broken file, in words about its own code
        raise MeshError(f"{src}: cannot read it as {suffix[1:].upper()}: the file is malformed, truncated "
                        f"or uses a feature the loader does not support") from None
    finally:
        if copy is not None:
            os.unlink(copy)
    linear_colors = src.lower().endswith((".glb", ".gltf"))  # glTF's COLOR_0 is linear; PLY/OFF/OBJ colours are sRGB
    parts = []
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geom = scene.geometry.get(name)
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        t = np.asarray(transform, dtype=np.float64)
        v = np.asarray(geom.vertices, dtype=np.float64)
        if not np.isfinite(v).all():
            raise MeshError(f"{src}: NaN or Inf in the vertex coordinates")
        faces = np.asarray(geom.faces, dtype=np.int64)
        # A mirroring node turns the facets inside out unless the winding turns too.
        if np.linalg.det(t[:3, :3]) < 0:
            faces = faces[:, [0, 2, 1]]
        # Reading the cache, not the property: the property would compute normals.
        stored = geom._cache.cache.get("vertex_normals")
        stored = _transform_normals(np.asarray(stored, dtype=np.float64), t[:3, :3]) \
            if stored is not None and np.shape(stored) == v.shape else None
        colors, uvs, material, texture = _appearance(geom, len(v), linear_colors, src, hints)
        parts.append((v @ t[:3, :3].T + t[:3, 3], faces, stored, colors, uvs, material, texture, str(node)))
    if not parts and src.lower().endswith(".ply"):
        p, f, n = _read_strips(src, scene)
        return [(p, f, n, None, None, None, None, "")]
    if not parts:
        raise MeshError(f"{src}: the mesh has no triangles (a point cloud, or faces the loader did not read)")
    return parts


def _appearance(geom, n_vertices: int, linear_colors: bool, src: str, hints=None):
    """(vertex colours, uvs, material keys, texture) of a trimesh geometry, by README's mapping table;
    ``hints`` (file_textures.Hints) say how the file's textures wrap and where an MTL moves them."""
    from .file_textures import Hints
    from .texture import Texture, srgb_to_linear

    hints = hints if hints is not None else Hints()
    visual = geom.visual
    colors = uvs = material = texture = None
    if getattr(visual, "kind", None) == "vertex":
        rgb = np.asarray(visual.vertex_colors, dtype=np.float64)[:, :3] / 255.0
    else:  # glTF's COLOR_0 beside a material: trimesh keeps it among the vertex attributes
        attributes = getattr(visual, "vertex_attributes", None)
        rgb = _unit_colors(attributes.get("color")) if attributes is not None else None
    if rgb is not None and rgb.shape == (n_vertices, 3) and np.isfinite(rgb).all():
        colors = rgb if linear_colors else srgb_to_linear(rgb)
    mat = getattr(visual, "material", None)
    uv = getattr(visual, "uv", None)
    if uv is not None and np.shape(uv) == (n_vertices, 2) and np.isfinite(uv).all():
        uvs = np.asarray(uv, dtype=np.float64)  # kept for a texture the scene may put on the mesh
    if mat is not None and hasattr(visual, "uv") and not _made_up(mat):
        material, image = _material_keys(mat)
        hint = hints.for_material(mat)
        if image is None and hint.picture is not None:  # a map_Kd with options, whose name trimesh misread
            image = _open_picture(hint.picture)
            if image is None:
                warn(f"{src}: the material's picture {hint.picture} is missing or unreadable; "
                     "its colour factor is used")
        if image is not None and uvs is not None:
            if hint.moves_uvs:
                uvs = uvs * np.asarray(hint.scale) + np.asarray(hint.offset)
            try:
                texture = Texture(np.asarray(image.convert("RGB")), *hint.wrap, source=f"{src} (texture)")
            except (OSError, ValueError, MeshError):
                texture = None  # an unreadable picture: the surface keeps its colour factor
    return colors, uvs, material, texture


def _resolver(src: str):
    """trimesh's file resolver, also trying the name percent-decoded: glTF URIs are URIs (a space is
    %20, as exporters write it), and trimesh looks them up as written, losing the file's pictures."""
    from urllib.parse import unquote

    from trimesh.resolvers import FilePathResolver

    class Decoding(FilePathResolver):
        def get(self, name):
            try:
                return super().get(name)
            except Exception:  # trimesh raises what the file system raises, and more
                if unquote(name) == name:
                    raise
                return super().get(unquote(name))

    return Decoding(src)


def _unit_colors(values) -> np.ndarray | None:
    """RGB in [0, 1] from a colour attribute stored as floats or as normalised 8- or 16-bit integers."""
    if values is None:
        return None
    c = np.asarray(values)
    if c.ndim != 2 or c.shape[1] < 3:
        return None
    scale = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(c.dtype, 1.0)
    return np.clip(c[:, :3].astype(np.float64) / scale, 0.0, 1.0)


def _made_up(mat) -> bool:
    """trimesh's stand-in for texture coordinates without a material: a grey SimpleMaterial with a
    2x2 grey picture and none of a file's keys. It is not the file's, so it must not darken the mesh."""
    image = getattr(mat, "image", None)
    return (type(mat).__name__ == "SimpleMaterial" and vars(mat).get("_name") is None and not getattr(mat, "kwargs", None)
            and "_glossiness" not in vars(mat) and image is not None and image.size == (2, 2)
            and len(np.unique(np.asarray(image).reshape(4, -1), axis=0)) == 1)


def _open_picture(path: str):
    """A PIL image of ``path``, or None where it is missing or unreadable (the colour factor then stays)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            im.load()
            return im.copy()
    except (OSError, UnidentifiedImageError, ValueError):
        return None


def _material_keys(mat) -> tuple[dict, object]:
    """The Material keys a file's material sets, and its diffuse picture (a PIL image or None).

    OBJ/MTL (trimesh's SimpleMaterial): Ka, Kd, Ks, Ns give ka, kd, ks, shininess.
    glTF (PBRMaterial): the base colour b (factor, linear) and metalness m give
    kd = ka = b·(1 − m) and ks = 0.04·(1 − m) + b·m (the reflectance at normal
    incidence of metallic-roughness); the roughness r gives the shininess of the
    Phong lobe matching Blinn's 2/α² − 2 with α = r², a quarter of it, in [1, 10⁴].
    A metallicRoughnessTexture scales m and r by its mean blue and green (the
    model has one ks and shininess a material, not one a texel): without it the
    factors' default of 1 would make a textured file's metal black.
    """
    def rgb(values, scale=255.0):
        return tuple(float(x) for x in np.clip(np.asarray(values, dtype=np.float64)[:3] / scale, 0.0, 1.0))

    if hasattr(mat, "baseColorFactor") or hasattr(mat, "metallicFactor"):
        base = np.asarray(rgb(mat.baseColorFactor) if mat.baseColorFactor is not None else (1.0, 1.0, 1.0))
        metal = 1.0 if getattr(mat, "metallicFactor", None) is None else float(mat.metallicFactor)
        rough = 1.0 if getattr(mat, "roughnessFactor", None) is None else float(mat.roughnessFactor)
        packed = getattr(mat, "metallicRoughnessTexture", None)
        if packed is not None:
            try:
                texels = np.asarray(packed.convert("RGB"), dtype=np.float64) / 255.0  # linear, as glTF stores it
                rough, metal = rough * float(texels[..., 1].mean()), metal * float(texels[..., 2].mean())
            except (OSError, ValueError):
                pass  # an unreadable picture: the factors alone
        metal, rough = min(max(metal, 0.0), 1.0), min(max(rough, 0.0), 1.0)
        alpha2 = max(rough**4, 1e-8)
        keys = {"kd": tuple(base * (1 - metal)), "ka": tuple(base * (1 - metal)),
                "ks": tuple(0.04 * (1 - metal) + base * metal),
                "shininess": float(min(max((2.0 / alpha2 - 2.0) / 4.0, 1.0), 1e4))}
        return keys, getattr(mat, "baseColorTexture", None)
    keys = {}
    for key, attr in (("ka", "ambient"), ("kd", "diffuse"), ("ks", "specular")):
        value = getattr(mat, attr, None)
        if value is not None:
            keys[key] = rgb(value)
    gloss = getattr(mat, "glossiness", None)
    if gloss is not None and np.isfinite(gloss):
        # Ns below 1 (0 is common) would make (R·V)^n light every point alike: 1 is the broadest lobe.
        keys["shininess"] = float(min(max(gloss, 1.0), 1e4))
    return keys, getattr(mat, "image", None)


def _read_strips(src: str, scene):
    """A PLY whose faces are triangle strips: trimesh read its vertices, we read the strips."""
    from .ply_strips import StripError, read_strips

    try:
        triangles = read_strips(src)
    except (StripError, ValueError, OSError) as exc:
        raise MeshError(f"{src}: cannot read its triangle strips ({exc})") from None
    clouds = [g for g in scene.geometry.values() if hasattr(g, "vertices")]
    if triangles is None or len(triangles) == 0 or len(clouds) != 1:
        raise MeshError(f"{src}: the mesh has no triangles (a point cloud, or faces the loader did not read)")
    vertices = np.asarray(clouds[0].vertices, dtype=np.float64)
    if not np.isfinite(vertices).all():
        raise MeshError(f"{src}: NaN or Inf in the vertex coordinates")
    return vertices, triangles, None


def _transform_normals(normals: np.ndarray, linear: np.ndarray) -> np.ndarray:
    """Normals follow the inverse transpose so they stay perpendicular under non-uniform scale."""
    try:
        inv_t = np.linalg.inv(linear).T
    except np.linalg.LinAlgError:
        raise MeshError("a scene node has a singular transform") from None
    return normals @ inv_t.T
