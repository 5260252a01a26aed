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
# Faces per block: the temporaries of a block stay in cache, where whole-mesh
# temporaries would cost hundreds of MB of fresh pages on a million faces.
_BLOCK = 1 << 15


def _face_block(cols, faces: np.ndarray):
    """One block of faces: the cross product (3 arrays), its length, the corner
    angles (3, n) and a validity mask, all on contiguous 1-D component arrays."""
    v = [[col[faces[:, k]] for col in cols] for k in range(3)]  # v[corner][component]
    e0 = [v[1][c] - v[0][c] for c in range(3)]
    e1 = [v[2][c] - v[1][c] for c in range(3)]
    e2 = [v[0][c] - v[2][c] for c in range(3)]
    # (v1 - v0) × (v2 - v0) = e2 × e0; np.cross is several times slower than this.
    cross = (e2[1] * e0[2] - e2[2] * e0[1], e2[2] * e0[0] - e2[0] * e0[2], e2[0] * e0[1] - e2[1] * e0[0])
    length = np.sqrt(cross[0] ** 2 + cross[1] ** 2 + cross[2] ** 2)
    sq = [e[0] ** 2 + e[1] ** 2 + e[2] ** 2 for e in (e0, e1, e2)]
    ok = (length > _DEGENERATE_REL * np.maximum(np.maximum(sq[0], sq[1]), sq[2])) & np.isfinite(length)
    # Corner angles by atan2 (exact for slivers): |a × b| is twice the area at
    # every corner, so the one cross product serves all three.
    dots = [-(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) for a, b in ((e0, e2), (e1, e0), (e2, e1))]
    angles = np.arctan2(length, np.stack(dots))
    return cross, length, angles, ok


def _blocks(p: np.ndarray, faces: np.ndarray):
    cols = [np.ascontiguousarray(p[:, c], dtype=np.float64) for c in range(3)]
    for start in range(0, len(faces), _BLOCK):
        sl = slice(start, start + _BLOCK)
        yield sl, _face_block(cols, faces[sl])


def _faces_pass(p: np.ndarray, faces: np.ndarray, weighting: str | None):
    """Unit face normals, their mask and, for a weighting, the per-corner weights
    (3, F) and per-face vectors (3, F) that vertex normals accumulate."""
    n = len(faces)
    fn = np.empty((n, 3))
    ok = np.empty(n, dtype=bool)
    corner_w = np.empty((3, n)) if weighting else None
    vec = np.empty((3, n)) if weighting else None
    for sl, (cross, length, angles, good) in _blocks(p, faces):
        ok[sl] = good
        inv = np.divide(1.0, length, out=np.zeros_like(length), where=good)
        for c in range(3):
            fn[sl, c] = np.where(good, cross[c] * inv, _FALLBACK[c])
        if weighting is None:
            continue
        use = good.astype(np.float64)  # degenerate faces add nothing
        if weighting == "angle":
            corner_w[:, sl] = angles * use
            vec[:, sl] = fn[sl].T
        elif weighting == "area":
            corner_w[:, sl] = use
            vec[:, sl] = np.stack(cross) * use
        else:
            corner_w[:, sl] = use
            vec[:, sl] = fn[sl].T
    return fn, ok, corner_w, vec


def face_normals(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit face normals (F, 3) and a mask (F,) of faces that have one.

    Degenerate faces get the fallback +Z normal and ``False`` in the mask.
    """
    fn, ok, _, _ = _faces_pass(np.asarray(positions, dtype=np.float64), np.asarray(faces, dtype=np.int64), None)
    return fn, ok


def _mix(x: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser: every input bit reaches every output bit."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def weld(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique positions and, per vertex, the index of its unique position.

    Sorting one 64-bit hash of each position is several times faster than
    np.unique over the rows; a collision (never seen, but possible) is caught
    and settled by the exact row comparison.
    """
    p = np.ascontiguousarray(positions, dtype=np.float64)
    if len(p) == 0:
        return p, np.zeros(0, dtype=np.intp)
    bits = (p + 0.0).view(np.uint64)  # + 0.0 turns -0.0 into 0.0: the same point, the same bits
    with np.errstate(over="ignore"):
        h = _mix(bits[:, 0] ^ _mix(bits[:, 1] ^ _mix(bits[:, 2])))
    order = np.argsort(h, kind="stable")
    hs = h[order]
    starts = np.empty(len(p), dtype=bool)
    starts[0] = True
    np.not_equal(hs[1:], hs[:-1], out=starts[1:])
    inverse = np.empty(len(p), dtype=np.intp)
    inverse[order] = np.cumsum(starts) - 1
    first = order[starts]  # stable sort: each group's smallest original index
    if len(first) < len(p) and not (p[first][inverse] == p).all():
        rows = (p + 0.0).view(np.dtype((np.void, 24))).ravel()
        _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    return p[first], inverse.ravel()


def vertex_normals(positions: np.ndarray, faces: np.ndarray, weighting: str = "angle") -> np.ndarray:
    """Unit vertex normals (V, 3) accumulated from the faces around each vertex (welded)."""
    return mesh_normals(positions, faces, weighting)[0]


def mesh_normals(positions: np.ndarray, faces: np.ndarray, weighting: str = "angle"):
    """Vertex normals (V, 3), face normals (F, 3) and the non-degenerate mask (F,), in one pass."""
    if weighting not in WEIGHTINGS:
        raise ValueError(f"unknown normal weighting {weighting!r}; expected one of {', '.join(WEIGHTINGS)}")
    faces = np.asarray(faces, dtype=np.int64)
    welded, index = weld(positions)
    if len(welded) < len(index):
        vn, fn, ok = _vertex_normals(welded, index[faces], weighting)
        return vn[index], fn, ok
    return _vertex_normals(np.asarray(positions, dtype=np.float64), faces, weighting)


def _vertex_normals(p: np.ndarray, faces: np.ndarray, weighting: str):
    fn, ok, corner_w, vec = _faces_pass(p, faces, weighting)
    flat_idx = faces.T.reshape(-1)  # corner-major: every face's first corner, then second, then third
    acc = np.empty((len(p), 3))
    for c in range(3):
        acc[:, c] = np.bincount(flat_idx, (corner_w * vec[c]).reshape(-1), minlength=len(p))
    # The sum of the weights' lengths tells a true cancellation (a folded sheet)
    # from a small but meaningful sum. Angle and uniform vectors are unit ones.
    magnitude = corner_w if weighting != "area" else corner_w * np.linalg.norm(vec, axis=0)
    total = np.bincount(flat_idx, magnitude.reshape(-1), minlength=len(p))
    return _unitize_with_fallback(acc, total, faces, fn, ok), fn, ok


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


def unitize_file_normals(normals: np.ndarray, estimate) -> np.ndarray:
    """Renormalise normals read from a file; zero or non-finite ones take the
    estimated normal, which ``estimate()`` computes only when one is needed."""
    n = np.asarray(normals, dtype=np.float64)
    length = np.linalg.norm(n, axis=1)
    usable = np.isfinite(length) & (length > 1e-300)
    if usable.all():
        return n / length[:, None]
    out = np.array(estimate(), dtype=np.float64, copy=True)
    out[usable] = n[usable] / length[usable, None]
    return out
