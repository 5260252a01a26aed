"""OBJ polygons of five or more corners, triangulated by ear clipping before trimesh reads the file. No GL.

trimesh splits every polygon as a fan from its first corner, which is right
for a convex one only: a concave face (a ring, an L, a CAD outline) comes out
with triangles across its holes and outside its edges. Here each such face
line is replaced by the triangles of an ear clipping of the polygon projected
on its own plane (Newell's normal), keeping every corner's ``v/vt/vn`` token
as written, so trimesh still splits vertices, names groups and reads
materials as before. Triangles and quads are left to trimesh.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

CHUNK = 16 << 20  # bytes scanned at a time: the scan's temporaries stay a few times this


def has_polygons(path: str) -> bool:
    """Whether an OBJ has a face line of five or more corners: a numpy scan of the bytes, no parse
    (about 1 ms a MB; a regular expression took ten times as long)."""
    try:
        with open(path, "rb") as fh:
            rest = b""
            while True:
                block = fh.read(CHUNK)
                data = rest + block
                cut = data.rfind(b"\n") + 1 if block else len(data)
                if cut and _block_has_polygons(np.frombuffer(data, np.uint8, count=cut)):
                    return True
                if not block:
                    return False
                rest = data[cut:]
    except OSError:
        return False


def _block_has_polygons(raw: np.ndarray) -> bool:
    """The test on whole lines: count the words after each ``f`` that starts a line."""
    newline = np.flatnonzero(raw == 10)
    starts = np.concatenate([[0], newline + 1])
    starts = starts[starts < len(raw) - 1]
    faces = starts[(raw[starts] == 102) & ((raw[starts + 1] == 32) | (raw[starts + 1] == 9))]  # "f " or "f\t"
    if not len(faces):
        return False
    ends = np.append(newline, len(raw))[np.searchsorted(newline, faces)]
    blank = (raw == 32) | (raw == 9)
    word = ~blank & (raw != 10) & (raw != 13)
    begins = np.flatnonzero(blank[:-1] & word[1:]) + 1  # where a word starts after a blank
    words = np.searchsorted(begins, ends) - np.searchsorted(begins, faces)
    return bool((words >= 5).any())


def triangulated_copy(path: str) -> str | None:
    """A temporary copy of the OBJ with its polygons ear-clipped (the caller removes it), or None
    when there is nothing to do. Lines that do not parse are copied as they are, for trimesh to judge."""
    if not has_polygons(path):
        return None
    with open(path, "rb") as fh:
        lines = fh.read().decode("utf-8", errors="surrogateescape").splitlines()
    positions: list[tuple[float, float, float]] = []
    out = []
    for line in lines:
        words = line.split()
        if words and words[0] == "v" and len(words) >= 4:
            try:
                positions.append((float(words[1]), float(words[2]), float(words[3])))
            except ValueError:
                positions.append((np.nan, np.nan, np.nan))
        elif words and words[0] == "f" and len(words) >= 6:
            corners = words[1:]
            index = [_vertex_index(c, len(positions)) for c in corners]
            if all(i is not None and 0 <= i < len(positions) for i in index):
                tris = ear_clip(np.array([positions[i] for i in index], dtype=np.float64))
                out.extend("f " + " ".join(corners[k] for k in tri) for tri in tris)
                continue
        out.append(line)
    fd, tmp = tempfile.mkstemp(prefix="shadeview-", suffix=".obj")
    with os.fdopen(fd, "wb") as fh:
        fh.write(("\n".join(out) + "\n").encode("utf-8", errors="surrogateescape"))
    return tmp


def _vertex_index(token: str, count: int) -> int | None:
    try:
        i = int(token.split("/")[0])
    except ValueError:
        return None
    return i - 1 if i > 0 else count + i  # OBJ counts from 1; negative indices count back from the last vertex


def ear_clip(points: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangles (corner indices, in the polygon's winding) covering a simple polygon of (N, 3) points.

    The polygon is projected on the plane of its Newell normal. Ears are cut
    where the corner is convex and no other corner lies in the ear; a polygon
    with none (self-intersecting, or degenerate) falls back to a fan of what is
    left, as trimesh would have done with all of it.
    """
    n = len(points)
    if n < 3 or not np.isfinite(points).all():
        return [(0, i, i + 1) for i in range(1, n - 1)]
    normal = np.zeros(3)
    for i in range(n):  # Newell's method: robust for concave and nearly collinear polygons
        a, b = points[i], points[(i + 1) % n]
        normal += ((a[1] - b[1]) * (a[2] + b[2]), (a[2] - b[2]) * (a[0] + b[0]), (a[0] - b[0]) * (a[1] + b[1]))
    axis = int(np.argmax(np.abs(normal)))
    if normal[axis] == 0:
        return [(0, i, i + 1) for i in range(1, n - 1)]
    u, v = (axis + 1) % 3, (axis + 2) % 3  # cyclic: the projection turns the way the normal says
    if normal[axis] < 0:  # keep the projection counter-clockwise, so convex means a positive turn
        u, v = v, u
    xy = points[:, [u, v]]
    left = list(range(n))
    tris = []
    while len(left) > 3:
        m = len(left)
        for k in range(m):
            i, j, l = left[k - 1], left[k], left[(k + 1) % m]
            if _cross(xy[i], xy[j], xy[l]) <= 0:
                continue  # a reflex (or flat) corner is no ear
            # A corner at the same place as one of the ear's is the other end of a bridge (a ring stored
            # as one polygon, its hole reached by a cut there and back): it does not block the ear.
            others = [q for q in left if q not in (i, j, l) and not any((xy[q] == xy[e]).all() for e in (i, j, l))]
            if others and _inside(xy[others], xy[i], xy[j], xy[l]).any():
                continue
            tris.append((i, j, l))
            left.pop(k)
            break
        else:  # no ear: not a simple polygon; a fan of the rest
            tris.extend((left[0], left[t], left[t + 1]) for t in range(1, len(left) - 1))
            return tris
    tris.append(tuple(left))
    return tris


def _cross(a, b, c) -> float:
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def _inside(p: np.ndarray, a, b, c) -> np.ndarray:
    """Which points lie in the closed triangle abc (counter-clockwise)."""
    def side(s, t):
        return (t[0] - s[0]) * (p[:, 1] - s[1]) - (t[1] - s[1]) * (p[:, 0] - s[0])
    return (side(a, b) >= 0) & (side(b, c) >= 0) & (side(c, a) >= 0)
