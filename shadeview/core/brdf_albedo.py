"""The directional albedo of glTF 2.0's metallic-roughness BRDF (``pbr``), tabulated for the ambient term.

A uniform environment of radiance Ia reflects Ia × albedo(N·V), albedo = ∫ f(L, V) (N·L) dω_L over the
hemisphere, with f = (1 − F)·c_diff/π + F·D·V (glTF's Appendix B). F = f0 + (1 − f0)·s, s = (1 − V·H)^5,
is linear in f0, so the integral splits exactly into three tables:

    albedo = c_diff·(1 − f0)·E_d(N·V) + f0·A(N·V, α) + B(N·V, α)
    E_d = (1/π) ∫ (1 − s) (N·L) dω      (1 − F = (1 − f0)(1 − s); independent of α: H has no α)
    A   = ∫ (1 − s) D V (N·L) dω,  B = ∫ s D V (N·L) dω   (Karis's split of the specular part)

Each is integrated in float64 by the midpoint rule on an M × M grid of the unit square, mapped through
the inverse of the sampled density so that the integrand is smooth: cosine-weighted directions for E_d
(the density N·L/π cancels the cosine), GGX half vectors for A and B (density D·(N·H)/(4·V·H) for L:
D cancels, leaving F·V·(N·L)·4·(V·H)/(N·H)). ``TABLE`` is 32 × 32 nodes over N·V ∈ [0, 1] and
roughness ∈ [0, 1] (α = roughness², floored at ``ALPHA_MIN``), read bilinearly between nodes.
``python -m shadeview.core.brdf_albedo`` writes it (atomically) and prints the integration error: the
largest difference from the same table at twice the grid. Pure numpy.
"""

from __future__ import annotations

import functools
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

SIZE = 32  # nodes along N·V and along roughness
GRID = 256  # the midpoint rule's samples per axis of the unit square
# α = roughness² makes a mirror's D a delta, which no float can hold: every evaluation (the shaders, the
# table, the tests' reference) floors α here, a highlight of about 0.06° on a perfect mirror.
ALPHA_MIN = 1e-3
PATH = Path(__file__).with_name("brdf_albedo.npz")


def alpha_of(roughness):
    return np.maximum(np.asarray(roughness, float) ** 2, ALPHA_MIN)


def _midpoints(m: int) -> tuple[np.ndarray, np.ndarray]:
    u = (np.arange(m) + 0.5) / m
    return np.meshgrid(u, u, indexing="ij")


def diffuse_albedo(mu: float, m: int = GRID) -> float:
    """E_d(N·V = mu): (1/π) ∫ (1 − (1 − V·H)^5) (N·L) dω_L, cosine-weighted."""
    x1, x2 = _midpoints(m)
    cos_t = np.sqrt(1.0 - x1)
    sin_t = np.sqrt(x1)
    phi = 2 * math.pi * x2
    L = np.stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t], axis=-1)
    V = np.array([math.sqrt(max(1.0 - mu * mu, 0.0)), 0.0, mu])
    H = L + V
    H /= np.maximum(np.linalg.norm(H, axis=-1, keepdims=True), 1e-300)
    vh = np.clip(H @ V, 0.0, 1.0)
    return float(np.mean(1.0 - (1.0 - vh) ** 5))


def specular_albedo(mu: float, alpha: float, m: int = GRID) -> tuple[float, float]:
    """(A, B) at N·V = mu and α: ∫ (1 − s)·D·V·(N·L) dω and ∫ s·D·V·(N·L) dω, GGX half vectors."""
    x1, x2 = _midpoints(m)
    a2 = alpha * alpha
    cos_h = np.sqrt((1.0 - x1) / (1.0 + (a2 - 1.0) * x1))
    sin_h = np.sqrt(np.maximum(1.0 - cos_h * cos_h, 0.0))
    phi = 2 * math.pi * x2
    H = np.stack([sin_h * np.cos(phi), sin_h * np.sin(phi), cos_h], axis=-1)
    mu = max(mu, 1e-6)  # N·V = 0 exactly leaves V in the surface: its limit, the table's first node
    V = np.array([math.sqrt(max(1.0 - mu * mu, 0.0)), 0.0, mu])
    vh = H @ V
    L = 2.0 * vh[..., None] * H - V
    nl = L[..., 2]
    ok = (nl > 0) & (vh > 0)
    nl_c = np.where(ok, nl, 0.0)
    vis = 1.0 / ((nl_c + np.sqrt(a2 + (1 - a2) * nl_c ** 2)) * (mu + math.sqrt(a2 + (1 - a2) * mu * mu)))
    w = np.where(ok, vis * nl_c * 4.0 * np.abs(vh) / cos_h, 0.0)
    s = (1.0 - np.clip(vh, 0.0, 1.0)) ** 5
    return float(np.mean(w * (1.0 - s))), float(np.mean(w * s))


def integrate(size: int = SIZE, m: int = GRID) -> np.ndarray:
    """The table (size, size, 3): [N·V node, roughness node] → (A, B, E_d)."""
    nodes = np.linspace(0.0, 1.0, size)
    out = np.zeros((size, size, 3))
    for i, mu in enumerate(nodes):
        ed = diffuse_albedo(float(mu), m)
        for j, r in enumerate(nodes):
            out[i, j, :2] = specular_albedo(float(mu), float(alpha_of(r)), m)
            out[i, j, 2] = ed
    return out


@functools.lru_cache(maxsize=1)
def table() -> np.ndarray:
    """The shipped table (SIZE, SIZE, 3), float64: (A, B, E_d) at the nodes."""
    with np.load(PATH) as data:
        return np.array(data["table"], dtype=np.float64)


def lookup(mu, roughness, tab: np.ndarray | None = None) -> np.ndarray:
    """(A, B, E_d) at (N·V, roughness), bilinear between the nodes, (.., 3) float64: what the shader reads."""
    tab = table() if tab is None else tab
    n = tab.shape[0]
    x = np.clip(np.asarray(mu, float), 0, 1) * (n - 1)
    y = np.clip(np.asarray(roughness, float), 0, 1) * (n - 1)
    x0 = np.minimum(np.floor(x).astype(int), n - 2)
    y0 = np.minimum(np.floor(y).astype(int), n - 2)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    lo = tab[x0, y0] * (1 - fy) + tab[x0, y0 + 1] * fy
    hi = tab[x0 + 1, y0] * (1 - fy) + tab[x0 + 1, y0 + 1] * fy
    return lo * (1 - fx) + hi * fx


def write(path: Path = PATH, size: int = SIZE, m: int = GRID) -> float:
    """Integrate the table, write it atomically, and return its integration error (vs a 2m grid)."""
    return write_table(path, integrate, size, m)


def write_table(path: Path, integrate, size: int, m: int) -> float:
    """``integrate(size, m)`` written atomically to ``path`` beside its error against the 2m grid, returned;
    the sheen's table (sheen_albedo.py) is written the same way."""
    tab = integrate(size, m)
    error = float(np.abs(integrate(size, 2 * m) - tab).max())
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz")
    os.close(fd)
    try:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, table=tab, grid=np.array(m), error=np.array(error))
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return error


if __name__ == "__main__":
    err = write()
    print(f"{PATH.name}: {SIZE}x{SIZE}, midpoint {GRID}^2, max |table - table at {2 * GRID}^2| = {err:.2e}",
          file=sys.stderr)
