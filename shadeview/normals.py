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

import contextlib
import os
from collections import deque
from concurrent.futures import ThreadPoolExecutor

import numpy as np

WEIGHTINGS = ("angle", "area", "uniform")

# A face is degenerate when its doubled area is below this fraction of its
# longest squared edge: the normal of such a sliver is dominated by rounding.
_DEGENERATE_REL = 1e-12
_FALLBACK = np.array([0.0, 0.0, 1.0])
# Faces per block: the temporaries of a block stay in cache, where whole-mesh
# temporaries would cost hundreds of MB of fresh pages on a million faces.
_BLOCK = 1 << 15
# Below this many faces a pass takes milliseconds and threads would only add their start-up.
_PARALLEL_FACES = 1 << 17
_MAX_THREADS = 8


def _corner_angles(length: np.ndarray, dots: np.ndarray) -> np.ndarray:
    """atan2(length, dots) for length ≥ 0, through arctan.

    numpy vectorises arctan but runs arctan2 as a scalar libm loop: 0.06 s
    against 0.4 to 0.9 s for the 15.7M corners of a 5M-face mesh. Each branch
    is exact to a few ulp: arctan(y/x) for x > 0, and π/2 + arctan(-x/y) for
    x ≤ 0 (a right or obtuse corner, where -x/y may be inf: arctan gives π/2).
    Only 0/0, a degenerate face's corner, gives NaN, which the caller masks.
    """
    right = dots > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(right, length / dots, -dots / length)
    angles = np.arctan(t)
    angles[~right] += np.pi / 2
    return angles


def _face_block(cols, faces: np.ndarray):
    """One block of faces: the cross product (3 arrays), its length, the corner
    angles (3, n) and a validity mask, all on contiguous 1-D component arrays."""
    v = []
    for k in range(3):
        corner = np.ascontiguousarray(faces[:, k])  # take with a contiguous index runs twice as fast
        v.append([np.take(col, corner) for col in cols])  # v[corner][component]
    e0 = [v[1][c] - v[0][c] for c in range(3)]
    e1 = [v[2][c] - v[1][c] for c in range(3)]
    e2 = [v[0][c] - v[2][c] for c in range(3)]
    # (v1 - v0) × (v2 - v0) = e2 × e0; np.cross is several times slower than this.
    cross = (e2[1] * e0[2] - e2[2] * e0[1], e2[2] * e0[0] - e2[0] * e0[2], e2[0] * e0[1] - e2[1] * e0[0])
    length = np.sqrt(cross[0] ** 2 + cross[1] ** 2 + cross[2] ** 2)
    sq = [e[0] ** 2 + e[1] ** 2 + e[2] ** 2 for e in (e0, e1, e2)]
    ok = (length > _DEGENERATE_REL * np.maximum(np.maximum(sq[0], sq[1]), sq[2])) & np.isfinite(length)
    # Corner angles from atan2 (exact for slivers, unlike arccos of the dot):
    # |a × b| is twice the area at every corner, so the one cross product serves all three.
    dots = np.stack([-(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) for a, b in ((e0, e2), (e1, e0), (e2, e1))])
    return cross, length, _corner_angles(length, dots), ok


def _threads(n_faces: int) -> int:
    """Threads for a pass over ``n_faces``: numpy lets go of the GIL in its gathers,
    arithmetic and bincounts, so blocks run in parallel on the cores this process may use."""
    if n_faces < _PARALLEL_FACES:
        return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count() or 1
    return max(1, min(cores, _MAX_THREADS))


def _faces_pass(p: np.ndarray, faces: np.ndarray, weighting: str | None = None, prepare=None, sink=None):
    """Unit face normals (F, 3) and their mask, in blocks of faces on threads.

    For a weighting, ``prepare(sl, ok, corner_w, vec)`` receives each block's
    mask, per-corner weights (3, n) or None where every corner of a usable
    face weighs 1, and per-face vectors (3, n), while they are fresh (no
    (3, F) arrays are kept for the end), on the worker thread that computed
    the block; ``sink`` receives what it returns, on this thread, strictly in
    block order, so what the sink sums is the same to the last bit however
    many threads ran. Everything is
    component-major, so each block writes contiguous rows; the face normals
    returned are the transposed view.
    """
    n = len(faces)
    cols = [np.ascontiguousarray(p[:, c], dtype=np.float64) for c in range(3)]
    fn = np.empty((3, n))
    ok = np.empty(n, dtype=bool)

    def block(start: int):
        sl = slice(start, min(start + _BLOCK, n))
        cross, length, angles, good = _face_block(cols, faces[sl])
        ok[sl] = good
        inv = np.divide(1.0, length, out=np.zeros_like(length), where=good)
        for c in range(3):
            fn[c, sl] = np.where(good, cross[c] * inv, _FALLBACK[c])
        if sink is None:
            return None
        corner_w = np.where(good, angles, 0.0) if weighting == "angle" else None  # degenerate faces add nothing
        vec = [np.where(good, x, 0.0) for x in cross] if weighting == "area" else fn[:, sl]
        return prepare(sl, good, corner_w, vec)

    starts = range(0, n, _BLOCK)
    threads = _threads(n)
    if threads == 1:
        results = map(block, starts)
        for result in results:
            if result is not None:
                sink(result)
    else:
        with ThreadPoolExecutor(threads) as pool:
            # A window of blocks in flight: memory stays a few blocks deep
            # while the workers stay ahead of the sink.
            window = deque(pool.submit(block, s) for s in starts[: 2 * threads])
            for s in starts[2 * threads:]:
                result = window.popleft().result()
                window.append(pool.submit(block, s))
                if result is not None:
                    sink(result)
            while window:
                result = window.popleft().result()
                if result is not None:
                    sink(result)
    return fn.T, ok


def face_normals(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit face normals (F, 3) and a mask (F,) of faces that have one.

    Degenerate faces get the fallback +Z normal and ``False`` in the mask.
    """
    with small_pages():
        return _faces_pass(np.asarray(positions, dtype=np.float64), np.asarray(faces, dtype=np.int64))


def _mix(x: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser: every input bit reaches every output bit."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def _sharing(buckets: np.ndarray) -> np.ndarray:
    """Indices of the keys whose bucket holds another key too."""
    b = buckets.astype(np.intp)
    return np.flatnonzero(np.bincount(b, minlength=int(b.max()) + 1)[b] > 1)


def weld(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique positions and, per vertex, the index of its unique position.

    A 64-bit hash of each position is dropped into a table of about 3 buckets a
    vertex: a vertex alone in its bucket is unique for certain, and only the
    crowded rest (a few percent of an indexed scan after a second round,
    every duplicate of an STL) is sorted by hash. An indexed mesh with no duplicates thus costs a bincount,
    not a sort of every vertex. A hash collision (never seen, but possible) is
    caught and settled by the exact row comparison.
    """
    p = np.ascontiguousarray(positions, dtype=np.float64)
    n = len(p)
    if n == 0:
        return p, np.zeros(0, dtype=np.intp)
    bits = (p + 0.0).view(np.uint64)  # + 0.0 turns -0.0 into 0.0: the same point, the same bits
    with np.errstate(over="ignore"):
        # A finaliser per coordinate: xor-ing odd multiples instead maps (x, y, z) and
        # (-x, y, -z) to one hash (a sign flip is the top bit), and symmetric meshes collide.
        h = _mix(bits[:, 0] ^ _mix(bits[:, 1] ^ _mix(bits[:, 2])))
    # Two rounds of buckets, the top bits then the low bits of the crowded: a
    # vertex alone in either is unique, which leaves a few percent to sort.
    crowded = _sharing(h >> np.uint64(64 - max(4, int(n).bit_length() + 1)))
    if len(crowded) > 1024:
        low = h[crowded] & np.uint64((1 << (int(len(crowded)).bit_length() + 1)) - 1)
        crowded = crowded[_sharing(low)]
    rep = np.arange(n)  # each vertex's representative: the smallest index at its position
    if len(crowded):
        order = crowded[np.argsort(h[crowded], kind="stable")]
        hs = h[order]
        starts = np.empty(len(order), dtype=bool)
        starts[0] = True
        np.not_equal(hs[1:], hs[:-1], out=starts[1:])
        rep[order] = order[starts][np.cumsum(starts) - 1]  # stable sort: each group's smallest index
    is_rep = rep == np.arange(n)
    if is_rep.all():
        return p, rep
    if not (p[rep] == p).all():
        rows = (p + 0.0).view(np.dtype((np.void, 24))).ravel()
        _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
        return p[first], inverse.ravel()
    first = np.flatnonzero(is_rep)
    return p[first], (np.cumsum(is_rep) - 1)[rep]


@contextlib.contextmanager
def small_pages():
    """numpy asks Linux for transparent huge pages for every array over 4 MB.
    Where the kernel compacts memory to find them (THP defrag "madvise", the
    default on many VMs), faulting in fresh arrays costs 5x more: 0.18 against
    0.04 s for 100 MB here, 0.3 s of a 5M-face load. The loaders' arrays are
    touched once, so plain pages serve them better; numpy's setting is restored after."""
    try:
        from numpy._core.multiarray import _set_madvise_hugepage
    except ImportError:  # numpy < 2 keeps it under numpy.core; without it, nothing to change
        try:
            from numpy.core.multiarray import _set_madvise_hugepage
        except ImportError:
            yield
            return
    before = _set_madvise_hugepage(False)
    try:
        yield
    finally:
        _set_madvise_hugepage(before)


def vertex_normals(positions: np.ndarray, faces: np.ndarray, weighting: str = "angle") -> np.ndarray:
    """Unit vertex normals (V, 3) accumulated from the faces around each vertex (welded)."""
    return mesh_normals(positions, faces, weighting)[0]


def mesh_normals(positions: np.ndarray, faces: np.ndarray, weighting: str = "angle"):
    """Vertex normals (V, 3), face normals (F, 3) and the non-degenerate mask (F,), in one pass."""
    if weighting not in WEIGHTINGS:
        raise ValueError(f"unknown normal weighting {weighting!r}; expected one of {', '.join(WEIGHTINGS)}")
    faces = np.asarray(faces, dtype=np.int64)
    with small_pages():
        welded, index = weld(positions)
        if len(welded) < len(index):
            vn, fn, ok = _vertex_normals(welded, index[faces], weighting)
            return vn[index], fn, ok
        return _vertex_normals(np.asarray(positions, dtype=np.float64), faces, weighting)


def _corner_terms(weighting: str, ok: np.ndarray, corner_w, vec):
    """What each corner of a chunk adds: per-component vectors (3 of n) for
    corner k as ``terms(k)``, and the weights' lengths per corner (3 of n)."""
    if weighting == "uniform":
        use = ok.astype(np.float64)  # degenerate faces add nothing
        vec = [vec[c] * use for c in range(3)]
        return (lambda k, c: vec[c]), [use] * 3
    if weighting == "area":
        return (lambda k, c: vec[c]), [np.sqrt(vec[0] ** 2 + vec[1] ** 2 + vec[2] ** 2)] * 3
    return (lambda k, c: corner_w[k] * vec[c]), corner_w


def _vertex_normals(p: np.ndarray, faces: np.ndarray, weighting: str):
    n = len(p)
    acc = np.zeros((3, n))
    bound = [0.0]

    def prepare(sl, good, corner_w, vec):  # on a worker: everything but the additions
        terms, magnitude = _corner_terms(weighting, good, corner_w, vec)
        corners = [np.ascontiguousarray(faces[sl, k]) for k in range(3)]
        return corners, [[terms(k, c) for c in range(3)] for k in range(3)], sum(float(m.sum()) for m in magnitude)

    def accumulate(item):  # here, in block order
        corners, terms, magnitude = item
        bound[0] += magnitude
        for k in range(3):
            for c in range(3):
                np.add.at(acc[c], corners[k], terms[k][c])

    fn, ok = _faces_pass(p, faces, weighting, prepare, accumulate)
    length = np.sqrt(acc[0] ** 2 + acc[1] ** 2 + acc[2] ** 2)
    # The sum of the weights' lengths at a vertex tells a true cancellation (a
    # folded sheet) from a small but meaningful sum. The sum over the whole mesh
    # bounds every vertex's, so only vertices that fail against the bound need
    # their own sum: the same test as summing them all, at a fraction of the cost.
    with np.errstate(invalid="ignore"):
        suspect = ~(np.isfinite(length) & (length > 1e-9 * bound[0]) & (length > 0))
    usable = ~suspect
    if suspect.any():
        total = _totals(p, faces[suspect[faces].any(axis=1)], weighting, n)
        with np.errstate(invalid="ignore"):
            usable |= np.isfinite(length) & (length > 1e-9 * total) & (length > 0)
    return _unitize_with_fallback(acc, length, usable, faces, fn, ok), fn, ok


def _totals(p: np.ndarray, faces: np.ndarray, weighting: str, n: int) -> np.ndarray:
    """Per vertex, the sum of the weights' lengths over ``faces`` (a few, around suspect vertices)."""
    total = np.zeros(n)

    def add(item):
        sl, magnitude = item
        for k in range(3):
            np.add.at(total, faces[sl, k], magnitude[k])

    _faces_pass(p, faces, weighting, lambda sl, good, w, v: (sl, _corner_terms(weighting, good, w, v)[1]), add)
    return total


def _unitize_with_fallback(acc: np.ndarray, length: np.ndarray, usable: np.ndarray, faces: np.ndarray,
                           fn: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """(V, 3) unit normals from the sums ``acc`` (3, V); unusable ones fall back."""
    out = np.empty((len(length), 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        for c in range(3):
            out[:, c] = acc[c] / length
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
