"""Face and vertex normals of a triangle mesh, in vectorised float64 numpy.

No GL and no trimesh here: trimesh's own ``vertex_normals`` falls back to a
quadratic Python loop without scipy (see shared/NOTES.md), so shadeview never
calls it. Weightings:

* ``angle``: each face adds its unit normal times the corner angle at the vertex
  (Thürrner & Wüthrich 1998), which makes the result independent of how a
  surface patch happens to be triangulated;
* ``area``: each face adds its unnormalised cross product (weight = 2 × area);
* ``uniform``: each face adds its unit normal.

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


def face_normals(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit face normals (F, 3) and a mask (F,) of faces that have one.

    Degenerate faces get the fallback +Z normal and ``False`` in the mask.
    """
    p = np.asarray(positions, dtype=np.float64)
    tri = p[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(cross, axis=1)
    edges = tri - np.roll(tri, -1, axis=1)
    longest_sq = np.max(np.einsum("fij,fij->fi", edges, edges), axis=1)
    ok = (length > _DEGENERATE_REL * longest_sq) & np.isfinite(length)
    normals = np.tile(_FALLBACK, (len(faces), 1))
    normals[ok] = cross[ok] / length[ok, None]
    return normals, ok


def _corner_angles(tri: np.ndarray) -> np.ndarray:
    """Interior angle (F, 3) at each corner, by atan2 so slivers stay exact."""
    angles = np.empty(tri.shape[:2])
    for k in range(3):
        a = tri[:, (k + 1) % 3] - tri[:, k]
        b = tri[:, (k + 2) % 3] - tri[:, k]
        angles[:, k] = np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))
    return angles


def vertex_normals(positions: np.ndarray, faces: np.ndarray, weighting: str = "angle") -> np.ndarray:
    """Unit vertex normals (V, 3) accumulated from the faces around each vertex."""
    if weighting not in WEIGHTINGS:
        raise ValueError(f"unknown normal weighting {weighting!r}; expected one of {', '.join(WEIGHTINGS)}")
    p = np.asarray(positions, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    n_vertices = len(p)
    fn, ok = face_normals(p, faces)
    good = faces[ok]
    if weighting == "angle":
        weights = _corner_angles(p[good])[:, :, None] * fn[ok][:, None, :]
    elif weighting == "area":
        tri = p[good]
        cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        weights = np.repeat(cross[:, None, :], 3, axis=1)
    else:
        weights = np.repeat(fn[ok][:, None, :], 3, axis=1)
    flat_idx = good.reshape(-1)
    flat_w = weights.reshape(-1, 3)
    acc = np.stack([np.bincount(flat_idx, flat_w[:, c], minlength=n_vertices) for c in range(3)], axis=1)
    # The sum of the weights' lengths tells a true cancellation (a folded sheet)
    # from a small but meaningful sum.
    total = np.bincount(flat_idx, np.linalg.norm(flat_w, axis=1), minlength=n_vertices)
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
