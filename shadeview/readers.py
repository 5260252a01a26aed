"""Binary PLY and STL read straight into numpy: one ``frombuffer`` per element, no per-face Python.

trimesh takes 1.5 s to read a 5M-face binary PLY that numpy maps in 0.1 s.
These readers handle the common layouts only (a binary PLY of triangles or
triangle strips whose elements before them have fixed-size rows; a binary
STL; an OBJ of bare vertices and triangles; an ASCII OFF, in ``off_reader``) and return None
for anything else, so the caller falls back to trimesh, which reads the rest
and words the errors for broken files. No GL, no trimesh.
"""

from __future__ import annotations

import mmap
import os
import warnings

import numpy as np

from .normals import small_pages
from .ply_strips import TYPES, StripError, parse_header, read_list, strips_to_triangles

_HEADER_MAX = 1 << 16  # a PLY header longer than this is not one we know
_STL_HEADER = 84
_STL_RECORD = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attr", "<u2")])


def read_fast(path: str):
    """(positions float64 (V, 3), faces int64 (F, 3), stored vertex normals or None,
    linear vertex colours or None), or None."""
    suffix = os.path.splitext(path)[1].lower()
    if suffix not in (".ply", ".stl", ".obj", ".off"):
        return None
    try:
        with small_pages():
            if suffix in (".obj", ".off"):
                with open(path, "rb") as fh:
                    data = fh.read()
                if suffix == ".off":  # here for its colours, which trimesh drops
                    from .off_reader import read_off

                    return read_off(data)
                return _read_obj(data)
            with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
                return _read_ply(data) if suffix == ".ply" else _read_stl(data)
    except (OSError, ValueError, KeyError, IndexError, BufferError, StripError):  # odd or broken: trimesh words it
        return None


def _read_stl(data) -> tuple | None:
    if len(data) < _STL_HEADER:
        return None
    n = int(np.frombuffer(data, "<u4", 1, 80)[0])
    if n == 0 or len(data) != _STL_HEADER + n * _STL_RECORD.itemsize:
        return None  # ASCII STL, or a binary one whose count disagrees with its length
    records = np.frombuffer(data, _STL_RECORD, n, _STL_HEADER)
    # Three corners of their own per triangle, as trimesh reads them; the
    # normals weld coincident corners, so shared edges still shade smoothly.
    positions = records["corners"].reshape(-1, 3).astype(np.float64)
    return positions, np.arange(3 * n, dtype=np.int64).reshape(-1, 3), None, None


def _parse_header(data):
    end = data.find(b"end_header", 0, _HEADER_MAX)
    if not data[:4].startswith(b"ply") or end < 0:
        return None
    body = data.find(b"\n", end) + 1
    header = parse_header(bytes(data[:end]).decode("ascii").splitlines(), strict=True)
    if header is None:
        return None
    fmt, elements = header
    if fmt not in ("binary_little_endian", "binary_big_endian") or body <= 0:
        return None
    return ("<" if fmt == "binary_little_endian" else ">"), elements, body


def _read_ply(data) -> tuple | None:
    header = _parse_header(data)
    if header is None:
        return None
    order, elements, offset = header
    vertices = faces = None
    for name, count, props in elements:
        if name == "tristrips" and faces is None:
            fmt = "binary_little_endian" if order == "<" else "binary_big_endian"
            faces = strips_to_triangles(read_list(data, offset, props, fmt, count))
            break
        if name == "face":
            if len(props) != 1 or props[0][0] != "list" or props[0][3] not in ("vertex_indices", "vertex_index"):
                return None
            _, count_type, index_type, _ = props[0]
            rows = np.dtype([("n", order + TYPES[count_type]), ("i", order + TYPES[index_type], 3)])
            if count == 0 or offset + count * rows.itemsize > len(data):
                return None
            table = np.frombuffer(data, rows, count, offset)
            if not (table["n"] == 3).all():
                return None  # quads or polygons: trimesh triangulates them
            faces = table["i"].astype(np.int64)
            break  # what follows the faces is nothing we draw
        if any(p[0] == "list" for p in props):
            return None  # a variable-size element (tristrips among them) before the faces
        row = np.dtype([(p[0], order + TYPES[p[1]]) for p in props])
        if offset + count * row.itemsize > len(data):
            return None
        if name == "vertex":
            vertices = np.frombuffer(data, row, count, offset)
        offset += count * row.itemsize
    if vertices is None or faces is None or len(faces) == 0 or not {"x", "y", "z"} <= set(vertices.dtype.names):
        return None
    positions = _columns(vertices, ("x", "y", "z"))
    names = set(vertices.dtype.names)
    normals = _columns(vertices, ("nx", "ny", "nz")) if {"nx", "ny", "nz"} <= names else None
    colors = None
    if {"red", "green", "blue"} <= names:
        if vertices.dtype["red"].kind != "u" or vertices.dtype["red"].itemsize != 1:
            return None  # float or 16-bit colours: trimesh reads those
        from .texture import srgb_to_linear  # 8-bit PLY colours are sRGB, like the pictures they come from

        colors = srgb_to_linear(_columns(vertices, ("red", "green", "blue")) / 255.0)
    return positions, faces, normals, colors


_V, _F, _HASH, _SPACE, _TAB, _LF, _CR = (ord(c) for c in "vf# \t\n\r")
_MAX_RUNS = 4096  # v and f lines interleaved more often than this: trimesh reads it as well as we would


def _read_obj(data: bytes) -> tuple | None:
    """The plainest OBJ only: ``v x y z`` and ``f a b c`` lines, comments and blank lines.

    Texture coordinates, normals, groups, materials, polygons and negative
    indices go to trimesh, which splits vertices, names objects and
    triangulates. What is left is parsed a run of lines at a time by
    ``np.fromstring``, as trimesh parses it, so the numbers are the same.
    """
    if not data:
        return None
    raw = np.frombuffer(data, np.uint8)
    starts = np.concatenate([[0], np.flatnonzero(raw == _LF) + 1])
    starts = starts[starts < len(raw)]
    first = raw[starts]
    second = raw[np.minimum(starts + 1, len(raw) - 1)]
    spaced = (second == _SPACE) | (second == _TAB)
    kind = np.zeros(len(starts), np.int8)  # 0 blank or comment, 1 vertex, 2 face
    kind[(first == _V) & spaced] = 1
    kind[(first == _F) & spaced] = 2
    if not ((kind > 0) | (first == _HASH) | (first == _LF) | (first == _CR)).all():
        return None
    ends = np.append(starts[1:], len(raw))
    vertices = _runs(data, starts, ends, kind == 1, b"v", np.float64)
    faces = _runs(data, starts, ends, kind == 2, b"f", np.int64)
    if vertices is None or faces is None or len(faces) == 0 or faces.min() < 1 or faces.max() > len(vertices):
        return None
    faces -= 1
    # trimesh keeps only the vertices that faces use, in file order: so do we.
    used = np.zeros(len(vertices), bool)
    used[faces.ravel()] = True
    if not used.all():
        remap = np.cumsum(used) - 1
        vertices, faces = vertices[used], remap[faces]
    return vertices, faces, None, None


def _runs(data: bytes, starts, ends, selected, letter: bytes, dtype):
    """The (N, 3) numbers of the selected lines, parsed one run of consecutive lines at a time."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], selected.view(np.int8), [0]])))
    if len(edges) // 2 > _MAX_RUNS:
        return None
    parts = []
    for a, b in edges.reshape(-1, 2):
        chunk = data[starts[a]:ends[b - 1]]
        if dtype is np.int64 and (b"/" in chunk or b"-" in chunk):
            return None  # v/vt/vn corners or relative indices
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # text that is not all numbers: not ours to read
            values = np.fromstring(chunk.replace(letter, b" "), dtype=dtype, sep=" ")
        if len(values) != 3 * (b - a):
            return None  # a fourth coordinate, vertex colours or a polygon
        parts.append(values.reshape(-1, 3))
    return np.concatenate(parts) if parts else np.zeros((0, 3), dtype)


def _columns(table: np.ndarray, names) -> np.ndarray:
    fields = [table.dtype.fields[name] for name in names]
    kind, start = fields[0][0], fields[0][1]
    if all(t == kind and at == start + k * kind.itemsize for k, (t, at, *_) in enumerate(fields)):
        # Side by side in each row (x y z, as nearly every file has them): one (N, 3) view, one cast.
        first = table[names[0]]
        side_by_side = np.lib.stride_tricks.as_strided(first, (len(table), 3), (first.strides[0], kind.itemsize),
                                                       writeable=False)
        return side_by_side.astype(np.float64)
    out = np.empty((len(table), 3), dtype=np.float64)
    for k, name in enumerate(names):
        out[:, k] = table[name]
    return out
