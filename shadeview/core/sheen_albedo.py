"""The directional albedo E_sheen of KHR_materials_sheen's sheen lobe, tabulated for its albedo scaling and the
ambient term (``pbr`` with a sheen).

The lobe, as the extension's implementation notes and the Khronos Sample Renderer write it, with sheen colour 1:
f_sheen = D·V, α = sheenRoughness² (floored at brdf_albedo's ``ALPHA_MIN``, as everything under ``pbr``),

    D = (2 + 1/α)·sin(θ_h)^(1/α) / (2π)                                  the "Charlie" distribution
    V = min(1, 1 / ((1 + Λ(N·V) + Λ(N·L))·4·(N·V)·(N·L)))               the "Charlie" visibility
    Λ(x) = exp(l(x)) for x < 0.5, exp(2·l(0.5) − l(1 − x)) else,  l(x) = a/(1 + b·x^c) + d·x + e

(a..e between Estevez and Kulla's two fits by (1 − α)²). The spec's visibility has no clamp; the Sample
Renderer clamps it at 1, which keeps the lobe finite where N·V or N·L is 0, and so do the shaders and this
table. E(N·V, r) = ∫ D·V·(N·L) dω_L, the sheen's part of what a uniform environment reflects, is integrated
in float64 by the midpoint rule on an M × M grid of the unit square mapped through the inverse of the
distribution's own density D·(N·H) for the half vector (sin θ_h = u^(1/(2 + 1/α))), L its mirror image of V:
D cancels, leaving V·(N·L)·4·(V·H)/(N·H). ``TABLE`` is 32 × 32 nodes over N·V ∈ [0, 1] and sheen roughness
∈ [0, 1], read bilinearly. ``python -m shadeview.core.sheen_albedo`` writes it (atomically) and prints the
integration error: the largest difference from the same table at twice the grid. Pure numpy.
"""

from __future__ import annotations

import functools
import math
import sys
from pathlib import Path

import numpy as np

from shadeview.core.brdf_albedo import ALPHA_MIN, write_table

SIZE = 32  # nodes along N·V and along sheen roughness
GRID = 256  # the midpoint rule's samples per axis
PATH = Path(__file__).with_name("sheen_albedo.npz")
# Estevez and Kulla's fits of l(x) at α = 0 and α = 1 (the extension's a..e), mixed by (1 − α)².
_FIT_1 = (21.5473, 3.82987, 0.19823, -1.97760, -4.32054)
_FIT_0 = (25.3245, 3.32435, 0.16801, -1.27393, -4.85967)


def alpha_of(roughness):
    return np.maximum(np.asarray(roughness, float) ** 2, ALPHA_MIN)


def _l(x, alpha):
    t = (1.0 - alpha) ** 2
    a, b, c, d, e = (p1 + (p0 - p1) * t for p1, p0 in zip(_FIT_1, _FIT_0))
    return a / (1.0 + b * np.power(x, c)) + d * x + e


def lambda_sheen(cos_t, alpha):
    x = np.abs(np.asarray(cos_t, float))
    return np.where(x < 0.5, np.exp(_l(np.minimum(x, 0.5), alpha)),
                    np.exp(2.0 * _l(0.5, alpha) - _l(np.clip(1.0 - x, 0.0, 0.5), alpha)))


def distribution(nh, alpha):
    """The Charlie distribution D at N·H."""
    sin2 = np.maximum(1.0 - np.asarray(nh, float) ** 2, 0.0)
    return (2.0 + 1.0 / alpha) * sin2 ** (0.5 / alpha) / (2.0 * math.pi)


def visibility(nl, nv, alpha):
    """The Charlie visibility, clamped at 1 (the Sample Renderer's V_Sheen)."""
    den = (1.0 + lambda_sheen(nv, alpha) + lambda_sheen(nl, alpha)) * 4.0 * np.asarray(nv) * np.asarray(nl)
    with np.errstate(divide="ignore"):
        return np.minimum(1.0, 1.0 / den)


def albedo(mu: float, roughness: float, m: int = GRID) -> float:
    """E_sheen(N·V = mu, sheen roughness): ∫ D·V·(N·L) dω_L, half vectors drawn from D·(N·H)."""
    alpha = float(alpha_of(roughness))
    u = (np.arange(m) + 0.5) / m
    x1, x2 = np.meshgrid(u, u, indexing="ij")
    sin_h = x1 ** (1.0 / (2.0 + 1.0 / alpha))
    cos_h = np.sqrt(np.maximum(1.0 - sin_h * sin_h, 0.0))
    phi = 2 * math.pi * x2
    H = np.stack([sin_h * np.cos(phi), sin_h * np.sin(phi), cos_h], axis=-1)
    mu = max(mu, 1e-6)  # N·V = 0 leaves V in the surface: its limit, the table's first node
    V = np.array([math.sqrt(max(1.0 - mu * mu, 0.0)), 0.0, mu])
    vh = H @ V
    nl = 2.0 * vh * cos_h - mu
    ok = (nl > 0) & (vh > 0) & (cos_h > 0)
    nl_c = np.where(ok, nl, 1.0)
    w = visibility(nl_c, mu, alpha) * nl_c * 4.0 * vh / np.where(ok, cos_h, 1.0)
    return float(np.mean(np.where(ok, w, 0.0)))


def integrate(size: int = SIZE, m: int = GRID) -> np.ndarray:
    """The table (size, size): [N·V node, sheen roughness node] → E_sheen."""
    nodes = np.linspace(0.0, 1.0, size)
    return np.array([[albedo(float(mu), float(r), m) for r in nodes] for mu in nodes])


@functools.lru_cache(maxsize=1)
def table() -> np.ndarray:
    """The shipped table (SIZE, SIZE), float64."""
    with np.load(PATH) as data:
        return np.array(data["table"], dtype=np.float64)


def row(roughness: float, tab: np.ndarray | None = None) -> np.ndarray:
    """E_sheen at the N·V nodes for one sheen roughness, interpolated along roughness (the shaders' u_sheen_row)."""
    tab = table() if tab is None else tab
    n = tab.shape[1]
    y = min(max(float(roughness), 0.0), 1.0) * (n - 1)
    j = min(int(math.floor(y)), n - 2)
    f = y - j
    return tab[:, j] * (1.0 - f) + tab[:, j + 1] * f


def write(path: Path = PATH, size: int = SIZE, m: int = GRID) -> float:
    """Integrate the table, write it atomically, and return its integration error (vs a 2m grid)."""
    return write_table(path, integrate, size, m)


if __name__ == "__main__":
    err = write()
    print(f"{PATH.name}: {SIZE}x{SIZE}, midpoint {GRID}^2, max |table - table at {2 * GRID}^2| = {err:.2e}",
          file=sys.stderr)
