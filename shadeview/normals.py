"""Face and vertex normals of a triangle mesh, in vectorised float64 numpy.

No GL and no trimesh here: trimesh's own ``vertex_normals`` falls back to a
quadratic Python loop without scipy (see shared/NOTES.md), so shadeview never
calls it. Weightings:

* ``angle``: each face adds its unit normal times the corner angle at the vertex
  (Thürrner & Wüthrich 1998), which makes the result independent of how a
  surface patch happens to be triangulated;
* ``area``: each face adds its unnormalised cross product (weight = 2 × area);
* ``uniform``: each face adds its unit normal.

Vertices at exactly the same position are welded first: loaders split a
vertex wherever its texture coordinates differ, and a UV seam is not a crease.
Hard edges come from ``file`` normals or flat shading.

Degenerate faces (zero area, collinear or repeated vertices) add nothing.
A vertex left with no usable normal takes the normal of a non-degenerate face
it belongs to, else +Z, so a normal is never NaN and never zero.
"""

from __future__ import annotations

import numpy as np

WEIGHTINGS = ("angle", "area", "uniform")

# A face is degenerate when its doubled area is below this fraction of its
# longest squared edge: the normal of such a sliver is dominated by rounding.
_DEGENERATE_REL = 1e-12
_FALLBACK = np.array([0.0, 0.0, 1.0])


def _geometry(p: np.ndarray, faces: np.ndarray):
    """Per face: the doubled-area cross product (F, 3), its length, the three
    edge vectors as component tuples, and a validity mask.

    Everything runs on contiguous 1-D component arrays: numpy is several
    times faster on those than on the columns of (F, 3) arrays or np.cross.
    """
    cols = [np.ascontiguousarray(p[:, c]) for c in range(3)]
    corner = [[col[faces[:, k]] for col in cols] for k in range(3)]  # corner[k][c]
    e0 = [corner[1][c] - corner[0][c] for c in range(3)]
    e1 = [corner[2][c] - corner[1][c] for c in range(3)]
    e2 = [corner[0][c] - corner[2][c] for c in range(3)]
    # (v1 - v0) × (v2 - v0) = e2 × e0
    cx = e2[1] * e0[2] - e2[2] * e0[1]
    cy = e2[2] * e0[0] - e2[0] * e0[2]
    cz = e2[0] * e0[1] - e2[1] * e0[0]
    length = np.sqrt(cx * cx + cy * cy + cz * cz)
    sq = [e[0] * e[0] + e[1] * e[1] + e[2] * e[2] for e in (e0, e1, e2)]
    longest_sq = np.maximum(np.maximum(sq[0], sq[1]), sq[2])
    ok = (length > _DEGENERATE_REL * longest_sq) & np.isfinite(length)
    return np.stack([cx, cy, cz], axis=1), length, (e0, e1, e2), ok


def face_normals(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit face normals (F, 3) and a mask (F,) of faces that have one.

    Degenerate faces get the fallback +Z normal and ``False`` in the mask.
    """
    cross, length, _, ok = _geometry(np.asarray(positions, dtype=np.float64), np.asarray(faces, dtype=np.int64))
    return _unit_faces(cross, length, ok), ok


def _unit_faces(cross: np.ndarray, length: np.ndarray, ok: np.ndarray) -> np.ndarray:
    normals = np.empty_like(cross)
    normals[:] = _FALLBACK
    normals[ok] = cross[ok] / length[ok, None]
    return normals


def _corner_angles(length: np.ndarray, edges) -> np.ndarray:
    """Interior angle (F, 3) at each corner, by atan2 so slivers stay exact.

    |a × b| is twice the area at every corner, so one cross product serves all three.
    """
    e0, e1, e2 = edges
    dots = [-(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) for a, b in ((e0, e2), (e1, e0), (e2, e1))]
    return np.arctan2(length[:, None], np.stack(dots, axis=1))


def weld(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique positions and, per vertex, the index of its unique position."""
    p = np.ascontiguousarray(positions, dtype=np.float64)
    # Sorting the rows as opaque 24-byte records is much faster than unique(axis=0).
    rows = p.view(np.dtype((np.void, 24))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    return p[first], inverse.ravel()


def vertex_normals(positions: np.ndarray, faces: np.ndarray, weighting: str = "angle") -> np.ndarray:
    """Unit vertex normals (V, 3) accumulated from the faces around each vertex (welded)."""
    if weighting not in WEIGHTINGS:
        raise ValueError(f"unknown normal weighting {weighting!r}; expected one of {', '.join(WEIGHTINGS)}")
    faces = np.asarray(faces, dtype=np.int64)
    welded, index = weld(positions)
    if len(welded) < len(index):
        return _vertex_normals(welded, index[faces], weighting)[index]
    return _vertex_normals(np.asarray(positions, dtype=np.float64), faces, weighting)


def _vertex_normals(p: np.ndarray, faces: np.ndarray, weighting: str) -> np.ndarray:
    cross, length, edges, ok = _geometry(p, faces)
    fn = _unit_faces(cross, length, ok)
    sel = slice(None) if ok.all() else ok  # a view, not a copy, in the common case
    good = faces[sel]
    if weighting == "angle":
        corner_w = _corner_angles(length[sel], [[c[sel] for c in e] for e in edges]).T  # (3, F)
        face_vec = fn[sel]
        magnitude = corner_w.reshape(-1)
    else:
        corner_w = None
        face_vec = cross[sel] if weighting == "area" else fn[sel]
        magnitude = np.tile(length[sel] if weighting == "area" else np.ones(len(good)), 3)
    # Corner-major order: all first corners, then all second, then all third.
    flat_idx = good.T.reshape(-1)
    acc = np.empty((len(p), 3))
    for c in range(3):
        comp = face_vec[:, c]
        weights = (corner_w * comp).reshape(-1) if corner_w is not None else np.tile(comp, 3)
        acc[:, c] = np.bincount(flat_idx, weights, minlength=len(p))
    # The sum of the weights' lengths tells a true cancellation (a folded sheet)
    # from a small but meaningful sum.
    total = np.bincount(flat_idx, magnitude, minlength=len(p))
    return _unitize_with_fallback(acc, total, faces, fn, ok)


def _unitize_with_fallback(
    acc: np.ndarray, total: np.ndarray, faces: np.ndarray, fn: np.ndarray, ok: np.ndarray
) -> np.ndarray:
    length = np.linalg.norm(acc, axis=1)
    usable = np.isfinite(length) & (length > 1e-9 * total) & (length > 0)
    out = np.empty_like(acc)
    out[usable] = acc[usable] / length[usable, None]
    missing = ~usable
    if missing.any():
        out[missing] = _FALLBACK
        # Any non-degenerate face through the vertex will do; a later face
        # simply overwrites an earlier one, which keeps this a vector operation.
        good = faces[ok]
        for k in range(3):
            corner = good[:, k]
            sel = missing[corner]
            out[corner[sel]] = fn[ok][sel]
    return out


def unitize_file_normals(normals: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Renormalise normals read from a file; zero or non-finite ones take ``fallback``."""
    n = np.asarray(normals, dtype=np.float64)
    length = np.linalg.norm(n, axis=1)
    usable = np.isfinite(length) & (length > 1e-300)
    out = np.array(fallback, dtype=np.float64, copy=True)
    out[usable] = n[usable] / length[usable, None]
    return out
