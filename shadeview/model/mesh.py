"""Triangle meshes on the host: the Mesh type, its validation, normals and topology, and a file's Parts.

Positions stay float64 here; the renderer decides what goes to the GPU.
Reading files is ``loaders``' work. No GL import, so everything in this
module is testable without a context.
"""

from __future__ import annotations

import os
import weakref
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from shadeview.core import srgb
from shadeview.geometry.crease import crease_normals
from shadeview.core.errors import MeshError
from shadeview.geometry.vectors import COORDINATE_LIMIT
from shadeview.geometry.tangents import vertex_tangents
from shadeview.model.materials import Material
from shadeview.core.memory import small_pages
from shadeview.geometry.normals import WEIGHTINGS, face_pass, mesh_normals, signed_volume, surface, unitize_file_normals
from shadeview.geometry.welding import weld_index

NORMAL_MODES = ("auto",) + WEIGHTINGS + ("file", "exact")
# A limit that turns an out-of-memory kill into a clear error (README: "Limits"; loaders has the file size's).
# A face costs about 100 bytes of peak host memory while it loads (benchmarks/large_scan.md) and 100 on the GPU.
DEFAULT_MAX_FACES = 20_000_000
# Instances of one object (SHADEVIEW_MAX_INSTANCES): each costs 104 bytes on the GPU and its faces count
# against SHADEVIEW_MAX_FACES as if they were its own.
DEFAULT_MAX_INSTANCES = 1_000_000
_EDGE_BLOCK = 1 << 14  # faces a block of closed_and_consistent
_ASIDE = np.iinfo(np.int64).max  # a loop's key in closed_and_consistent: past every key (n² < 2⁶³)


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


def checked_tangents(values, n: int, source: str) -> np.ndarray | None:
    """A file's (n, 4) tangents: finite, xyz of unit length and w = ±1 (within 1%, for quantized ones),
    made exact."""
    t = _vertex_array(values, (n, 4), "tangents", source)
    if t is None:
        return None
    length = np.linalg.norm(t[:, :3], axis=1)
    if not (np.abs(length - 1.0) <= 0.01).all() or not (np.abs(np.abs(t[:, 3]) - 1.0) <= 0.01).all():
        raise MeshError(f"{source}: tangents must have unit xyz and w = +1 or -1")
    return np.concatenate([t[:, :3] / length[:, None], np.sign(t[:, 3:])], axis=1)


def transformed_tangents(tangents, linear: np.ndarray) -> np.ndarray | None:
    """A file's tangents under a 3×3 linear map: xyz along the map, made unit again, and w turned where it
    mirrors (then N × T turns with it, and B = w·(N × T) must not)."""
    if tangents is None:
        return None
    xyz = tangents[:, :3] @ linear.T
    xyz /= np.maximum(np.linalg.norm(xyz, axis=1, keepdims=True), 1e-300)
    return np.concatenate([xyz, tangents[:, 3:] * np.sign(np.linalg.det(linear))], axis=1)


def _checked_arrays(positions, faces, source: str, copy: bool) -> tuple[np.ndarray, np.ndarray]:
    """Positions as float64 (N, 3) and faces as int64 (F, 3), refused in one line where they cannot be a mesh."""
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
    if p.size and float(np.abs(p).max()) > COORDINATE_LIMIT:
        raise MeshError(f"{source}: vertex coordinates reach {float(np.abs(p).max()):.3g}, past ±{COORDINATE_LIMIT:g} "
                        "(bounds and distances square them, and the GPU holds them in float32)")
    return p, f


def _given_normals(p: np.ndarray, f: np.ndarray, normals: str, file_normals, source: str):
    """(vertex normals, face normals, face_ok, what the pass found) for the modes ``file`` and ``exact``:
    the normals given, made unit, beside the faces' own."""
    if file_normals is None:
        what = "stores no vertex normals" if normals == "file" else "has no analytic normals (exact is for primitives)"
        raise MeshError(f"{source}: normals = {normals!r} but the mesh {what}")
    given = np.asarray(file_normals, dtype=np.float64)
    if given.shape != p.shape:
        raise MeshError(f"{source}: {len(given)} stored normals for {len(p)} vertices")
    fn, ok, volume = face_pass(p, f)
    vn = unitize_file_normals(given, lambda: mesh_normals(p, f, "angle")[0])
    return vn, fn, ok, {"signed_volume": volume}


def check_face_count(n: int, source: str) -> None:
    """Refuse more triangles than SHADEVIEW_MAX_FACES (DEFAULT_MAX_FACES) allows, before they are built."""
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
    colors: np.ndarray | None = None  # (V, 3) RGB in [0, 1] per vertex as the file stores them, or None
    # How the colours are coded: "linear" (glTF's COLOR_0, arrays given in Python) or "srgb" (PLY, OFF and
    # OBJ colours), which a colour-managed scene decodes (in the vertex program) and any other takes as stored.
    color_space: str = "linear"
    uvs: np.ndarray | None = None  # (V, 2) texture coordinates (v = 0 at the image's bottom), or None
    # (V, 2) a second set, read by the pictures whose uv_set is 1 (glTF's maps on another TEXCOORD_n, or
    # moved by another KHR_texture_transform, than the normal map's or base colour's), or None.
    uvs2: np.ndarray | None = None
    file_tangents: np.ndarray | None = None  # (V, 4) a file's unit tangents and handedness w = ±1, or None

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
        tangents=None,
        color_space: str = "linear",
        uvs2=None,
    ) -> "Mesh":
        """Validate raw arrays and compute normals with the chosen mode.

        ``file_normals`` carries the normals a file stored (mode ``file``) or the
        analytic ones of a primitive (mode ``exact``). ``copy=False`` keeps arrays
        that are already float64 and int64 instead of copying them: for a loader
        handing over arrays nobody else holds (a 5M-face scan's are 190 MB).
        ``tangents``: a file's (V, 4) tangents (unit xyz, w = ±1), which ``tangents`` then returns.
        ``color_space``: how ``colors`` are coded, "linear" or "srgb" (8-bit file colours, divided by 255).
        """
        if color_space not in ("linear", "srgb"):
            raise MeshError(f"{source}: color_space must be linear or srgb, got {color_space!r}")
        p, f = _checked_arrays(positions, faces, source, copy)
        if normals == "auto":  # the file's own normals when it has them, else corner angles with creases
            normals = "file" if file_normals is not None else "angle"
        # known: what the pass over the faces found, for the mesh's cached properties.
        if normals in WEIGHTINGS:
            s = surface(p, f, normals)
            vn, fn, ok = s.vertex, s.face, s.ok
            known = {"signed_volume": s.volume, "_welded": (s.welded_faces, len(p)), "_uses_every_vertex": s.all_used}
            if crease is not None and crease < 180.0:
                split = crease_normals(p, f, fn, ok, normals, crease, welded_faces=s.welded_faces, smooth_normals=vn)
                if split is not None:
                    known = {"signed_volume": s.volume}  # the same faces, but new vertices
                    origin_of, f, vn = split  # which of the file's vertices each new one copies
                    p = p[origin_of]
                    colors = None if colors is None else np.asarray(colors)[origin_of]
                    uvs = None if uvs is None else np.asarray(uvs)[origin_of]
                    uvs2 = None if uvs2 is None else np.asarray(uvs2)[origin_of]
                    tangents = None if tangents is None else np.asarray(tangents)[origin_of]
        elif normals in ("file", "exact"):
            vn, fn, ok, known = _given_normals(p, f, normals, file_normals, source)
        else:
            raise MeshError(f"{source}: unknown normals mode {normals!r}; expected one of {', '.join(NORMAL_MODES)}")
        mesh = cls(p, f, vn, fn, ok, source=source, normals=normals,
                   colors=_vertex_array(colors, (len(p), 3), "vertex colours", source, 0.0, 1.0),
                   uvs=_vertex_array(uvs, (len(p), 2), "texture coordinates", source),
                   uvs2=_vertex_array(uvs2, (len(p), 2), "second texture coordinates", source),
                   file_tangents=checked_tangents(tangents, len(p), source), color_space=color_space)
        mesh.__dict__.update(known)  # cached_property values, as if asked for already
        if mesh.signed_volume < 0 and mesh.is_closed:  # the volume first: it is the cheaper test
            return mesh._turned_round(file_normals)
        return mesh

    def _turned_round(self, file_normals) -> "Mesh":
        """The mesh with every face's winding reversed, for an inside-out file: every facet faces in.
        Turned round, it shades lit from outside, and culling and two-sided lighting see it as closed."""
        stored, turned = file_normals, True  # computed normals turn with the winding
        if stored is not None and self.normals in ("file", "exact"):
            agree = np.einsum("ij,ij->", self.vertex_normals[self.faces[:, 0]], self.face_normals)
            # Normals that face in with the old winding turn with it; outward ones stay.
            turned = agree > 0
            stored = -np.asarray(stored, dtype=np.float64) if turned else stored
        tangents = self.file_tangents
        if tangents is not None and turned:  # B = w·(N × T): a normal turned round turns w with it
            tangents = tangents * [1.0, 1.0, 1.0, -1.0]
        return type(self).from_arrays(self.positions, self.faces[:, [0, 2, 1]], normals=self.normals,
                                      file_normals=stored, source=self.source, copy=False, colors=self.colors,
                                      uvs=self.uvs, tangents=tangents, color_space=self.color_space, uvs2=self.uvs2)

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
                               colors=self.colors, uvs=self.uvs, tangents=transformed_tangents(self.file_tangents, linear),
                               color_space=self.color_space, uvs2=self.uvs2)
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
    def tangents(self) -> np.ndarray:
        """(V, 4) float64 tangent frames for a normal map: the file's, else ``tangents.vertex_tangents``
        of the ``uvs``."""
        if self.uvs is None:
            raise MeshError(f"{self.source}: a normal map needs texture coordinates, and the mesh has none")
        if self.file_tangents is not None:
            return self.file_tangents
        return vertex_tangents(self.positions, self.faces, self.vertex_normals, self.uvs)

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
    with small_pages():
        keys, loops = _edge_keys(f, np.int64(max(int(n), 1)))
        if loops:
            looped = np.sort(np.concatenate(loops))
            if (looped[1:] == looped[:-1]).any():
                return False
        edges = len(keys) - sum(len(x) for x in loops)
        if edges % 2:
            return False
        with np.errstate(over="ignore"):
            if loops:
                keys[keys == _ASIDE] = 0
            if keys.sum() != 0:  # (integer sums wrap; a key and its negation still cancel)
                return False
        return _keys_pair_up(keys, edges // 2)


def _edge_keys(f: np.ndarray, n: np.int64) -> tuple[np.ndarray, list[np.ndarray]]:
    """Every edge's signed key (closed_and_consistent), a loop's set to _ASIDE, and the loops' vertex ids."""
    keys = np.empty(3 * len(f), np.int64)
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
            key[same] = _ASIDE
    return keys, loops


def _keys_pair_up(keys: np.ndarray, half: int) -> bool:
    """Whether, sorted, the ``half`` negative keys are the ``half`` positive ones negated, none twice
    (the loops' zeros lie between)."""
    keys.sort()
    down, up = keys[:half], keys[len(keys) - half:]
    if not (down[-1:] < 0).all() or not (up[:1] > 0).all():
        return False
    return bool(np.array_equal(-down[::-1], up) and not (up[1:] == up[:-1]).any())


def checked_instances(values, n_faces: int, source: str) -> np.ndarray:
    """(N, 4, 4) float64 model matrices, checked where they enter: finite, affine, none singular (the
    rule of ``Mesh.transformed``), N within SHADEVIEW_MAX_INSTANCES and N·faces within SHADEVIEW_MAX_FACES.
    A read-only copy; an array this returned comes back as it is (a copied scene keeps its GPU buffers)."""
    if isinstance(values, np.ndarray) and _CHECKED.get(id(values)) is values and len(values) * n_faces <= limit(
            "SHADEVIEW_MAX_FACES", DEFAULT_MAX_FACES):
        return values
    m = np.array(values, dtype=np.float64)
    if m.ndim != 3 or m.shape[1:] != (4, 4) or len(m) == 0:
        raise MeshError(f"{source}: instances must be a non-empty (N, 4, 4) array of model matrices, got {m.shape}")
    cap = limit("SHADEVIEW_MAX_INSTANCES", DEFAULT_MAX_INSTANCES)
    if len(m) > cap:
        raise MeshError(f"{source}: {len(m):,} instances exceed the limit of {cap:,} (SHADEVIEW_MAX_INSTANCES)")
    check_face_count(len(m) * n_faces, source)
    if not np.isfinite(m).all():
        raise MeshError(f"{source}: NaN or Inf in the instance matrices")
    if not (m[:, 3] == [0.0, 0.0, 0.0, 1.0]).all():
        raise MeshError(f"{source}: an instance matrix's last row must be [0, 0, 0, 1] (affine)")
    det = np.linalg.det(m[:, :3, :3])
    scale = np.abs(m[:, :3, :3]).max(axis=(1, 2))
    bad = np.flatnonzero(~(np.abs(det) > 1e-12 * scale**3))
    if len(bad):
        raise MeshError(f"{source}: instance {bad[0]} is singular (determinant {det[bad[0]]:.3g})")
    m.flags.writeable = False
    _CHECKED[id(m)] = m
    return m


_CHECKED: "weakref.WeakValueDictionary[int, np.ndarray]" = weakref.WeakValueDictionary()


def instanced_mesh(mesh: "Mesh", instances: np.ndarray, source: str) -> "Mesh":
    """The mesh copied once per instance into one mesh, in float64: positions under each matrix, normals
    under its inverse transpose, the winding reversed where one mirrors (for overlays and counts; the
    renderer draws the instances from one copy)."""
    linear, shift = instances[:, :3, :3], instances[:, :3, 3]
    positions = np.einsum("nij,vj->nvi", linear, mesh.positions) + shift[:, None]
    normals = np.einsum("nji,vj->nvi", np.linalg.inv(linear), mesh.vertex_normals)  # inv(A)^T n
    mirrored = np.linalg.det(linear) < 0
    faces = np.where(mirrored[:, None, None], mesh.faces[None][..., [0, 2, 1]], mesh.faces[None])
    faces = faces + (np.arange(len(instances)) * len(mesh.positions))[:, None, None]
    tile = lambda a: None if a is None else np.tile(a, (len(instances), 1))  # noqa: E731
    return Mesh.from_arrays(positions.reshape(-1, 3), faces.reshape(-1, 3), normals="file",
                            file_normals=normals.reshape(-1, 3), source=source, colors=tile(mesh.colors),
                            uvs=tile(mesh.uvs), uvs2=tile(mesh.uvs2), color_space=mesh.color_space)


@dataclass(eq=False)
class Part:
    """One geometry of a mesh file, in world coordinates: its mesh, the file's material (a Material, checked
    where the loader mapped it, or None), its diffuse texture, its normal map and the map's scale; with
    ``instances`` (glTF's EXT_mesh_gpu_instancing), the mesh is in its own frame and each (4, 4) world
    matrix places one copy."""

    mesh: Mesh
    material: Material | None = None
    texture: object = None  # a shadeview.model.texture.Texture, or None
    name: str = ""
    normal_map: object = None  # a tangent-space Texture (glTF normalTexture), read as data, or None
    normal_scale: float = 1.0
    emission_map: object = None  # an sRGB Texture the emission factor multiplies (glTF emissiveTexture), or None
    linear_workflow: bool = False  # the format defines linear lighting and sRGB output (glTF)
    instances: np.ndarray | None = None  # (N, 4, 4) float64 world matrices, or None: the mesh is in the world
    # The Material fields the file sets (the rest are Material's defaults, which a scene's [material] may set).
    file_keys: frozenset[str] = frozenset()
    material_maps: object = None  # a texture.MaterialMaps (glTF metallic-roughness, occlusion), or None


def merge_meshes(meshes, source: str) -> Mesh:
    """One mesh of several, their normals kept (the viewer's overlays, a file's geometries as one)."""
    if len(meshes) == 1:
        return meshes[0]
    offsets = np.cumsum([0] + [len(m.positions) for m in meshes])
    spaces = {m.color_space for m in meshes}
    space = spaces.pop() if len(spaces) == 1 else "linear"  # mixed codings meet in linear values
    colors = [m.colors if m.colors is None or m.color_space == space else srgb.decode(m.colors) for m in meshes]
    return Mesh.from_arrays(np.concatenate([m.positions for m in meshes]),
                            np.concatenate([m.faces + o for m, o in zip(meshes, offsets)]),
                            normals="file", file_normals=np.concatenate([m.vertex_normals for m in meshes]),
                            source=source, colors=None if any(c is None for c in colors) else np.concatenate(colors),
                            color_space=space)
