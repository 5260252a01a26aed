"""Triangle strips in PLY files, which trimesh skips (it reads only "face").

Scanners' PLY files (igea.ply among them) store one ``tristrips`` element whose
list of vertex indices holds strips separated by -1. This reads that list for
binary files (either byte order) whose earlier elements have only
fixed-size properties, and turns the strips into triangles with the winding
alternating as the strip advances.
"""

from __future__ import annotations

import numpy as np

TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
          "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
          "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
          "int64": "i8", "uint64": "u8"}


class StripError(ValueError):
    """The file's strips cannot be read (a truncated or unusual file)."""


def read_strips(path: str) -> np.ndarray | None:
    """Triangles (T, 3) from the file's tristrips element, or None when it has none."""
    try:
        return _read_strips(path)
    except (KeyError, IndexError, TypeError) as exc:  # a property type or header line we do not know
        raise StripError(f"unsupported PLY header ({type(exc).__name__}: {exc})") from None


def _read_strips(path: str) -> np.ndarray | None:
    with open(path, "rb") as fh:
        data = fh.read()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        return None
    header = data[:end].decode("ascii", "replace").splitlines()
    body = data[data.index(b"\n", end) + 1:]
    fmt, elements = parse_header(header)
    names = [e[0] for e in elements]
    if "tristrips" not in names:
        return None
    offset = 0
    for name, count, props in elements:
        if name == "tristrips":
            indices = read_list(body, offset, props, fmt, count)
            return strips_to_triangles(indices)
        if any(p[0] == "list" for p in props):
            raise StripError(f"element {name!r} before tristrips has variable-size rows")
        offset += count * sum(np.dtype(TYPES[p[1]]).itemsize for p in props)
    return None


def parse_header(lines, strict: bool = False):
    """(format, [(element, count, properties)]) of a PLY header's lines; ``strict``:
    None for a line it does not know (the fast reader then leaves the file to trimesh)."""
    fmt, elements = None, []
    for line in lines:
        parts = line.split()
        if not parts or parts[0] in ("comment", "obj_info", "ply"):
            continue
        if parts[0] == "format":
            fmt = parts[1]
        elif parts[0] == "element":
            elements.append((parts[1], int(parts[2]), []))
        elif parts[0] == "property" and elements:
            if parts[1] == "list":
                elements[-1][2].append(("list", parts[2], parts[3], parts[4]))
            else:
                elements[-1][2].append((parts[2], parts[1]))
        elif strict:
            return None
    return fmt, elements


def read_list(body: bytes, offset: int, props, fmt: str, count: int) -> np.ndarray:
    if len(props) != 1 or props[0][0] != "list":
        raise StripError("tristrips must hold one list property")
    _, count_type, index_type, _ = props[0]
    if fmt == "ascii":
        raise StripError("ASCII tristrips are not supported")
    order = "<" if fmt == "binary_little_endian" else ">"
    ct, it = np.dtype(order + TYPES[count_type]), np.dtype(order + TYPES[index_type])
    out = []
    for _ in range(count):
        if offset + ct.itemsize > len(body):
            raise StripError("the file ends inside the strip list")
        n = int(np.frombuffer(body, ct, 1, offset)[0])
        offset += ct.itemsize
        if n < 0 or offset + n * it.itemsize > len(body):
            raise StripError("the file ends inside the strip list")
        out.append(np.frombuffer(body, it, n, offset).astype(np.int64))
        offset += n * it.itemsize
    return np.concatenate(out) if out else np.zeros(0, np.int64)


def strips_to_triangles(indices: np.ndarray) -> np.ndarray:
    """Strips separated by -1 into triangles; every other triangle is flipped to keep the winding."""
    idx = np.asarray(indices, dtype=np.int64)
    if idx.size < 3:
        return np.zeros((0, 3), np.int64)
    a, b, c = idx[:-2], idx[1:-1], idx[2:]
    valid = (a >= 0) & (b >= 0) & (c >= 0)
    # Position within its own strip decides the parity, so restart at every -1.
    restart = np.concatenate([[0], np.flatnonzero(idx < 0) + 1])
    strip_start = restart[np.searchsorted(restart, np.arange(len(a)), side="right") - 1]
    odd = ((np.arange(len(a)) - strip_start) % 2) == 1
    tri = np.stack([a, b, c], axis=1)
    tri[odd] = tri[odd][:, [1, 0, 2]]
    return tri[valid]
