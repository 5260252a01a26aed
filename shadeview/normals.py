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
    """Per face: the doubled-area cross product, its length, the three edge vectors, a validity mask."""
    v0, v1, v2 = p[faces[:, 0]], p[faces[:, 1]], p[faces[:, 2]]
    e0, e1, e2 = v1 - v0, v2 - v1, v0 - v2
    # (v1 - v0) × (v2 - v0) = e2 × e0, by components: np.cross is several times slower.
    cross = np.empty_like(e0)
    cross[:, 0] = e2[:, 1] * e0[:, 2] - e2[:, 2] * e0[:, 1]
    cross[:, 1] = e2[:, 2] * e0[:, 0] - e2[:, 0] * e0[:, 2]
    cross[:, 2] = e2[:, 0] * e0[:, 1] - e2[:, 1] * e0[:, 0]
    length = np.sqrt(np.einsum("ij,ij->i", cross, cross))
    longest_sq = np.maximum.reduce([np.einsum("ij,ij->i", e, e) for e in (e0, e1, e2)])
    ok = (length > _DEGENERATE_REL * longest_sq) & np.isfinite(length)
    return cross, length, (e0, e1, e2), ok


def face_normals(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit face normals (F, 3) and a mask (F,) of faces that have one.

    Degenerate faces get the fallback +Z normal and ``False`` in the mask.
    """
    cross, length, _, ok = _geometry(np.asarray(positions, dtype=np.float64), np.asarray(faces, dtype=np.int64))
    normals = np.empty_like(cross)
    normals[:] = _FALLBACK
    normals[ok] = cross[ok] / length[ok, None]
    return normals, ok


def _corner_angles(length: np.ndarray, edges) -> np.ndarray:
    """Interior angle (F, 3) at each corner, by atan2 so slivers stay exact.

    |a × b| is twice the area at every corner, so one cross product serves all three.
    """
    e0, e1, e2 = edges
    dots = [-np.einsum("ij,ij->i", a, b) for a, b in ((e0, e2), (e1, e0), (e2, e1))]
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
    fn = np.empty_like(cross)
    fn[:] = _FALLBACK
    fn[ok] = cross[ok] / length[ok, None]
    good = faces[ok]
    if weighting == "angle":
        corner_w = _corner_angles(length[ok], [e[ok] for e in edges])  # (F, 3)
        face_vec = fn[ok]
    elif weighting == "area":
        corner_w = np.ones((len(good), 3))
        face_vec = cross[ok]  # unnormalised: its length is twice the area
    else:
        corner_w = np.ones((len(good), 3))
        face_vec = fn[ok]
    flat_idx = good.reshape(-1)
    w = corner_w.reshape(-1)
    acc = np.stack(
        [np.bincount(flat_idx, (corner_w * face_vec[:, c, None]).reshape(-1), minlength=len(p)) for c in range(3)],
        axis=1,
    )
    # The sum of the weights' lengths tells a true cancellation (a folded sheet)
    # from a small but meaningful sum.
    magnitude = np.repeat(np.sqrt(np.einsum("ij,ij->i", face_vec, face_vec)), 3) * w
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
