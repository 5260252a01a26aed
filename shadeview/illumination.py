"""The illumination model in float64 numpy: the host-side twin of illumination.glsl.

The benchmark's ground truth (``truth.py``) evaluates it on the exact sphere.
The tests keep a separate, independently written reference, so this module
is itself checked rather than trusted.
"""

from __future__ import annotations

import math

import numpy as np

from .scene import AmbientLight, DirectionalLight, Material, SpotLight
from .vectors import unit


def _unit_rows(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = np.linalg.norm(v, axis=-1)
    safe = np.where(d > 0, d, 1.0)
    return np.where((d > 0)[..., None], v / safe[..., None], 0.0), d


def illuminate(P: np.ndarray, N: np.ndarray, eye, material: Material, lights) -> np.ndarray:
    """Unclamped RGB intensity (..., 3) at points P with unit normals N."""
    P = np.asarray(P, dtype=np.float64)
    N = np.asarray(N, dtype=np.float64)
    V, _ = _unit_rows(np.asarray(eye, dtype=np.float64) - P)
    kd, ks, n = np.asarray(material.kd), np.asarray(material.ks), float(material.shininess)
    total = np.zeros(P.shape)
    for light in lights:
        if isinstance(light, AmbientLight):
            total += np.asarray(material.ka) * np.asarray(light.intensity)
            continue
        L, factor = _incidence(light, P)
        ndotl = np.einsum("...k,...k->...", N, L)
        lit = ndotl > 0.0
        R = 2.0 * ndotl[..., None] * N - L
        rv = np.maximum(np.einsum("...k,...k->...", R, V), 0.0)
        lobe = np.ones_like(rv) if n == 0.0 else rv**n  # 0^0 = 1
        Ip = np.asarray(light.intensity)
        term = kd * Ip * np.maximum(ndotl, 0.0)[..., None] + ks * Ip * lobe[..., None]
        total += np.where(lit[..., None], factor[..., None] * term, 0.0)
    return total


def _incidence(light, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """L towards the light and f_att · f_spot at every point."""
    if isinstance(light, DirectionalLight):
        return np.broadcast_to(-unit(light.direction), P.shape), np.ones(P.shape[:-1])
    L, dist = _unit_rows(np.asarray(light.position, dtype=np.float64) - P)
    c, l, q = light.attenuation
    with np.errstate(divide="ignore"):
        factor = 1.0 / np.maximum(c + l * dist + q * dist * dist, np.finfo(np.float64).tiny)
    if isinstance(light, SpotLight):
        factor = factor * spot_factor(light, L)
    return L, factor


def spot_factor(light: SpotLight, L: np.ndarray) -> np.ndarray:
    cos_g = np.einsum("...k,k->...", -L, unit(light.direction))
    cos_cut = math.cos(math.radians(light.cutoff))
    cos_in = math.cos(math.radians(light.inner_deg))
    f = (cos_g >= cos_cut).astype(np.float64)
    if light.exponent:
        f *= np.maximum(cos_g, 0.0) ** light.exponent
    if cos_in > cos_cut:  # smoothstep(cos_cut, cos_in, cos_g)
        t = np.clip((cos_g - cos_cut) / (cos_in - cos_cut), 0.0, 1.0)
        f *= t * t * (3.0 - 2.0 * t)
    return f
