"""KHR_materials_pbrSpecularGlossiness as metallic-roughness, per texel: what illumination "pbr" reads of a
specular-glossiness material. Pure numpy (Pillow to resample a picture); no GL.

The conversion is the one the extension's appendix links to (its ``examples``, which glTF exporters and
Babylon.js use): the metalness m solves the quadratic that the forward map
``specular = lerp(0.04, b, m)``, ``diffuse = b·0.96·(1 − m)/(1 − max(specular))`` gives on the perceived
brightness sqrt(0.299 r² + 0.587 g² + 0.114 b²) of diffuse and specular; the base colour blends the
estimate from the diffuse with the one from the specular by m²; roughness = 1 − glossiness. It inverts
that forward map exactly for grey materials and approximately for coloured ones, whose channels share one
m (the round trip's worst case is stated in the extension table, measured by tests/test_gltf_specgloss.py).
"""

from __future__ import annotations

import numpy as np
from PIL import Image

from shadeview.core.srgb import decode, encode

DIELECTRIC_F0 = 0.04  # a dielectric's reflectance at normal incidence (ior 1.5), the conversion's constant
_EPSILON = 1e-6
# A 2048² picture pair is 4 M texels: the sRGB curves by table (decode: the 256 codes; encode: 2¹⁶ linear
# steps, finer than a code's near black, 1/(255·12.92)), float32 between, keep its conversion near 2 s.
_LINEAR = decode(np.arange(256) / 255.0).astype(np.float32)
_CODES = np.round(encode(np.arange(65536) / 65535.0) * 255.0).astype(np.uint8)


def perceived_brightness(rgb: np.ndarray) -> np.ndarray:
    """sqrt(0.299 r² + 0.587 g² + 0.114 b²) over the last axis."""
    return np.sqrt(rgb[..., 0] ** 2 * 0.299 + rgb[..., 1] ** 2 * 0.587 + rgb[..., 2] ** 2 * 0.114)


def solve_metallic(diffuse: np.ndarray, specular: np.ndarray, one_minus_specular: np.ndarray) -> np.ndarray:
    """m in [0, 1] of 0.04·m² + (d·(1 − s_max)/0.96 + s − 0.08)·m + (0.04 − s) = 0 on brightnesses d and s;
    0 where s is below a dielectric's 0.04 (no metal reflects less)."""
    a = DIELECTRIC_F0
    b = diffuse * one_minus_specular / (1.0 - DIELECTRIC_F0) + specular - 2.0 * DIELECTRIC_F0
    c = DIELECTRIC_F0 - specular
    root = (-b + np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))) / (2.0 * a)
    return np.where(specular < DIELECTRIC_F0, 0.0, np.clip(root, 0.0, 1.0))


def to_metal_rough(diffuse, specular, glossiness) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(base colour (..., 3), metallic (...), roughness (...)) of linear diffuse (..., 3), specular (..., 3)
    and glossiness (...), all in [0, 1]."""
    # float32 pictures stay float32 (numbers and lists are float64)
    return _converted(*(np.clip(_floats(a), 0.0, 1.0) for a in (diffuse, specular, glossiness)))


def _converted(diffuse, specular, glossiness):
    """``to_metal_rough`` of values already in [0, 1]."""
    # np.maximum of the channels, not max(axis=-1): numpy's reduction over a last axis of 3 is several times slower
    one_minus = 1.0 - np.maximum(np.maximum(specular[..., 0], specular[..., 1]), specular[..., 2])
    metallic = solve_metallic(perceived_brightness(diffuse), perceived_brightness(specular), one_minus)
    m = metallic[..., None]
    from_diffuse = diffuse * (one_minus[..., None] / (1.0 - DIELECTRIC_F0) / np.maximum(1.0 - m, _EPSILON))
    from_specular = (specular - DIELECTRIC_F0 * (1.0 - m)) / np.maximum(m, _EPSILON)
    base = np.clip(from_diffuse + (from_specular - from_diffuse) * m * m, 0.0, 1.0)
    return base, metallic, 1.0 - glossiness


def _floats(a) -> np.ndarray:
    a = np.asarray(a)
    return a if a.dtype == np.float32 else a.astype(np.float64)


def _resized(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """``image`` (H, W) or (H, W, C) uint8 resampled bilinearly to ``size`` (H, W); itself where it fits."""
    if image.shape[:2] == size:
        return image
    return np.asarray(Image.fromarray(image).resize((size[1], size[0]), Image.BILINEAR))


def converted_pictures(diffuse_factor, specular_factor, glossiness_factor, diffuse=None, diffuse_alpha=None,
                       specular=None, glossiness=None):
    """(base colour picture (H, W, 3) uint8 sRGB, its alpha (H, W) uint8 or None, metallic-roughness picture
    (H, W, 3) uint8 linear: G the roughness, B the metallic) of a specular-glossiness material whose
    pictures are ``diffuse`` (H, W, 3) sRGB with ``diffuse_alpha``, ``specular`` (H, W, 3) sRGB and
    ``glossiness`` (H, W) linear (its picture's A; None: 1), each uint8 and multiplied by its factor (linear).
    Two pictures of different sizes are resampled to the larger; one may be None (its factor alone)."""
    shapes = [p.shape[:2] for p in (diffuse, specular) if p is not None]
    size = (max(s[0] for s in shapes), max(s[1] for s in shapes))
    d = np.broadcast_to(np.clip(np.asarray(diffuse_factor, dtype=np.float32)[:3], 0, 1), (*size, 3))
    s = np.broadcast_to(np.clip(np.asarray(specular_factor, dtype=np.float32)[:3], 0, 1), (*size, 3))
    g = np.full(size, min(max(float(glossiness_factor), 0.0), 1.0), dtype=np.float32)
    if diffuse is not None:
        d = d * _LINEAR[_resized(diffuse, size)]
    if specular is not None:
        s = s * _LINEAR[_resized(specular, size)]
        if glossiness is not None:
            g = g * (_resized(glossiness, size) / np.float32(255.0))
    base, metallic, roughness = _converted(d, s, g)  # in [0, 1]: the factors are, and so are texels
    alpha = None if diffuse_alpha is None or diffuse is None else _resized(diffuse_alpha, size)
    mr = np.stack([np.zeros(size, dtype=np.uint8), _eight_bits(roughness), _eight_bits(metallic)], axis=-1)
    return _CODES[(base * np.float32(65535.0) + np.float32(0.5)).astype(np.uint16)], alpha, mr


def _eight_bits(values: np.ndarray) -> np.ndarray:
    return np.round(np.clip(values, 0.0, 1.0) * 255.0).astype(np.uint8)


def picture_means(specular: np.ndarray, glossiness: np.ndarray | None) -> tuple[np.ndarray, float]:
    """(the linear mean specular colour (3,), the mean glossiness) of a specular-glossiness picture: what a
    picture that cannot be aligned with the diffuse one contributes, times its factors."""
    mean = decode(specular / 255.0).reshape(-1, 3).mean(axis=0)
    return mean, 1.0 if glossiness is None else float((glossiness / 255.0).mean())

