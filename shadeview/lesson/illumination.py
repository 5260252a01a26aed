"""The illumination model in float64 numpy: the host-side twin of illumination_pars.glsl.

The benchmark's ground truth (``truth.py``) evaluates it on the exact sphere, and
the pixel inspector (``explain.py``) reads its every term, light by light. The
tests keep a separate, independently written reference, so this module is itself
checked rather than trusted.

It knows the three illumination models (a material's ``illumination``): Phong's R·V, Blinn–Phong's N·H
(H = (L + V)/|L + V|, ``R`` and ``rdotv`` then hold H and N·H), and glTF's BRDF (brdf_pars.glsl), whose
terms a light reports as ``D``, ``F`` and ``Vis`` beside its diffuse and specular terms; under ``pbr`` the
surface colour C is inside both (base = base_color·C), so they are given C (``color``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from shadeview.core import brdf_albedo, sheen_albedo
from shadeview.model.materials import has_clearcoat, has_sheen, specular_f0
from shadeview.model.scene import AmbientLight, DirectionalLight, Material, SpotLight
from shadeview.geometry.vectors import unit


class LightTerms(NamedTuple):
    """One direct light's every term at points P (arrays over P's leading axes; vectors (..., 3)).

    ``diffuse`` and ``specular`` are before f = f_att · f_spot, and before the surface colour C, which
    multiplies the diffuse term only; the specular term is 0 wherever N·L <= 0, as the shader has it."""

    L: np.ndarray  # unit, towards the light; 0 for a point light exactly at P
    R: np.ndarray  # 2(N·L)N − L
    f_att: np.ndarray
    f_spot: np.ndarray
    ndotl: np.ndarray
    rdotv: np.ndarray
    diffuse: np.ndarray  # kd·Ip·max(N·L, 0)
    specular: np.ndarray  # ks·Ip·max(R·V, 0)^n where N·L > 0
    visible: np.ndarray | float = 1.0  # 1 where the light reaches P, 0 in its cast shadow (lights with shadows)
    # glTF's BRDF (pbr): Trowbridge–Reitz D, the Smith visibility Vis, Schlick's F (RGB); None otherwise.
    # Its diffuse is (1 − F)·c_diff·Ip·max(N·L, 0), its specular π·F·D·Vis·Ip·max(N·L, 0), C inside both.
    D: np.ndarray | None = None
    F: np.ndarray | None = None
    Vis: np.ndarray | None = None

    @property
    def f(self) -> np.ndarray:
        return self.f_att * self.f_spot * self.visible


def _unit_rows(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = np.linalg.norm(v, axis=-1)
    safe = np.where(d > 0, d, 1.0)
    return np.where((d > 0)[..., None], v / safe[..., None], 0.0), d


def towards_eye(P: np.ndarray, eye) -> np.ndarray:
    """V at every point: unit, towards the eye (0 at the eye itself)."""
    return _unit_rows(np.asarray(eye, dtype=np.float64) - np.asarray(P, dtype=np.float64))[0]


def pbr_factors(material: Material, color=None) -> tuple[np.ndarray, np.ndarray, float]:
    """(c_diff, f0, α) of glTF's BRDF: base = base_color·C, c_diff = base·(1 − m), f0 = lerp(f0_ior, base, m),
    α = roughness² floored at brdf_albedo.ALPHA_MIN. The metallic and roughness may be arrays, one a point."""
    base = np.asarray(material.base_color, dtype=np.float64) * (1.0 if color is None else np.asarray(color))
    m = np.asarray(material.metallic, dtype=np.float64)  # one a point where a picture gives it (explain's texels)
    m = m[..., None] if m.ndim else float(m)
    f0 = specular_f0(material) * (1 - m) + base * m  # the ior's, times KHR_materials_specular's factors
    alpha = brdf_albedo.alpha_of(material.roughness)
    return base * (1 - m), f0, alpha if np.ndim(alpha) else float(alpha)


def _pbr_terms(light, P, N, V, material, color) -> LightTerms:
    L, f_att, f_spot = _incidence(light, P)
    c_diff, f0, alpha = pbr_factors(material, color)
    Hs = L + V
    H = np.where((np.linalg.norm(Hs, axis=-1) > 0)[..., None], _unit_rows(Hs)[0], N)
    dot = lambda a, b: np.einsum("...k,...k->...", a, b)  # noqa: E731
    ndotl, nh, nv, hl, hv = dot(N, L), dot(N, H), dot(N, V), dot(H, L), dot(H, V)
    a2 = alpha * alpha
    D = np.where(nh > 0, a2 / (math.pi * (nh * nh * (a2 - 1) + 1) ** 2), 0.0)
    anl, anv = np.abs(ndotl), np.abs(nv)
    Vis = np.where((hl > 0) & (hv > 0), 1.0 / ((anl + np.sqrt(a2 + (1 - a2) * anl**2))
                                                * (anv + np.sqrt(a2 + (1 - a2) * anv**2))), 0.0)
    F = f0 + (1 - f0) * ((1 - np.minimum(np.abs(hv), 1.0)) ** 5)[..., None]
    Ip = np.asarray(light.intensity, dtype=np.float64)
    w = np.maximum(ndotl, 0.0)[..., None] * Ip  # π·f·Ip·max(N·L, 0) with π·(1/π) = 1 on the diffuse lobe
    diffuse = (1 - F) * c_diff * w
    specular = math.pi * F * (D * Vis)[..., None] * w
    if has_sheen(material):  # KHR_materials_sheen: the base scaled, the sheen's lobe with the specular term
        sheen = np.asarray(material.sheen_color, dtype=np.float64)
        sa = float(sheen_albedo.alpha_of(material.sheen_roughness))
        nl1, nv1 = np.clip(ndotl, 0.0, 1.0), np.minimum(anv, 1.0)
        E = lambda x: np.interp(x, np.linspace(0, 1, sheen_albedo.SIZE),  # noqa: E731
                                sheen_albedo.row(material.sheen_roughness))
        scale = np.maximum(1 - sheen.max() * np.maximum(E(nv1), E(nl1)), 0.0)[..., None]
        lobe = sheen_albedo.distribution(nh, sa) * sheen_albedo.visibility(np.maximum(nl1, 1e-30), nv1, sa)
        diffuse, specular = diffuse * scale, specular * scale + math.pi * sheen * lobe[..., None] * w
    if has_clearcoat(material):  # KHR_materials_clearcoat: what lies beneath × (1 − c·F_c), the coat's lobe added
        c = _coat_weight(material, anv)[..., None]
        ca2 = float(brdf_albedo.alpha_of(material.clearcoat_roughness)) ** 2
        Dc = np.where(nh > 0, ca2 / (math.pi * (nh * nh * (ca2 - 1) + 1) ** 2), 0.0)
        Vc = np.where((hl > 0) & (hv > 0), 1.0 / ((anl + np.sqrt(ca2 + (1 - ca2) * anl**2))
                                                  * (anv + np.sqrt(ca2 + (1 - ca2) * anv**2))), 0.0)
        diffuse, specular = diffuse * (1 - c), specular * (1 - c) + math.pi * c * (Dc * Vc)[..., None] * w
    return LightTerms(L, H, f_att, f_spot, ndotl, nh, diffuse, specular, D=D, F=F, Vis=Vis)


def light_terms(light, P: np.ndarray, N: np.ndarray, V: np.ndarray, material: Material, color=None) -> LightTerms:
    """Every term of one direct light (directional, point or spot) at points P with unit normals N;
    ``color``: the surface colour C, which glTF's BRDF takes inside its terms (the classic models outside)."""
    P = np.asarray(P, dtype=np.float64)
    N = np.asarray(N, dtype=np.float64)
    if material.illumination == "pbr" and not material.unlit:
        return _pbr_terms(light, P, N, V, material, color)
    kd, ks = np.asarray(material.kd), np.asarray(material.ks)
    n = np.asarray(material.shininess, dtype=np.float64)  # one a point where a picture gives it (texels.py)
    L, f_att, f_spot = _incidence(light, P)
    ndotl = np.einsum("...k,...k->...", N, L)
    lit = ndotl > 0.0
    if material.illumination == "blinn":  # R holds H, rdotv N·H
        Hs = L + V
        R = np.where((np.linalg.norm(Hs, axis=-1) > 0)[..., None], _unit_rows(Hs)[0], N)
        rdotv = np.einsum("...k,...k->...", R, N)
    else:
        R = 2.0 * ndotl[..., None] * N - L
        rdotv = np.einsum("...k,...k->...", R, V)
    rv = np.maximum(rdotv, 0.0)
    lobe = np.where(n == 0.0, 1.0, rv**n)  # 0^0 = 1
    Ip = np.asarray(light.intensity, dtype=np.float64)
    diffuse = kd * Ip * np.maximum(ndotl, 0.0)[..., None]
    specular = np.where(lit[..., None], ks * Ip * lobe[..., None], 0.0)
    return LightTerms(L, R, f_att, f_spot, ndotl, rdotv, diffuse, specular)


def pbr_ambient(material: Material, lights, N, V, color=None) -> tuple[np.ndarray, np.ndarray]:
    """glTF's BRDF under ΣIa: (diffuse, specular) = ΣIa·c_diff·(1 − f0)·E_d(N·V) and ΣIa·(f0·A + B), the
    directional albedo's parts (core/brdf_albedo.py's table, read bilinearly as the shader reads it)."""
    Ia = sum((np.asarray(l.intensity, dtype=np.float64) for l in lights if isinstance(l, AmbientLight)), np.zeros(3))
    c_diff, f0, _ = pbr_factors(material, color)
    nv = np.einsum("...k,...k->...", N, V)
    A, B, E = np.moveaxis(brdf_albedo.lookup(nv, material.roughness), -1, 0)
    diffuse, specular = Ia * c_diff * (1 - f0) * E[..., None], Ia * (f0 * A[..., None] + B[..., None])
    if has_sheen(material):  # the base scaled by 1 − max3·E_sheen(N·V), the sheen's Ia·sheen_color·E_sheen added
        sheen = np.asarray(material.sheen_color, dtype=np.float64)
        e = np.interp(np.clip(nv, 0, 1), np.linspace(0, 1, sheen_albedo.SIZE),
                      sheen_albedo.row(material.sheen_roughness))[..., None]
        scale = np.maximum(1 - sheen.max() * e, 0.0)
        diffuse, specular = diffuse * scale, specular * scale + Ia * sheen * e
    if has_clearcoat(material):  # the coat's albedo c·F_c·(A + B) at its roughness, the rest × (1 − c·F_c)
        c = _coat_weight(material, np.abs(nv))[..., None]
        Ac, Bc, _ = np.moveaxis(brdf_albedo.lookup(nv, material.clearcoat_roughness), -1, 0)
        diffuse, specular = diffuse * (1 - c), specular * (1 - c) + Ia * c * (Ac + Bc)[..., None]
    return diffuse, specular


def _coat_weight(material: Material, anv) -> np.ndarray:
    """c·F_c, F_c = 0.04 + 0.96·(1 − |N·V|)⁵: KHR_materials_clearcoat's weight of its coat at |N·V|."""
    return float(material.clearcoat) * (0.04 + 0.96 * (1 - np.minimum(anv, 1.0)) ** 5)


def ambient_term(material: Material, lights) -> np.ndarray:
    """ka · ΣIa, which the surface colour C multiplies (the classic models; pbr's is ``pbr_ambient``)."""
    total = np.zeros(3)
    for light in lights:
        if isinstance(light, AmbientLight):
            total = total + np.asarray(material.ka) * np.asarray(light.intensity)
    return total


def illuminate_parts(P: np.ndarray, N: np.ndarray, eye, material: Material, lights) -> tuple[np.ndarray, np.ndarray]:
    """(D, S): the ambient and diffuse sum, which C multiplies, and the specular sum, unclamped (..., 3)."""
    P = np.asarray(P, dtype=np.float64)
    V = towards_eye(P, eye)
    if material.illumination == "pbr" and not material.unlit:  # C = 1 inside the terms; D + S is the sum
        D, S = (x * np.ones(P.shape) for x in pbr_ambient(material, lights, np.asarray(N, float), V))
    else:
        D = np.broadcast_to(ambient_term(material, lights), P.shape).copy()
        S = np.zeros(P.shape)
    for light in lights:
        if isinstance(light, AmbientLight):
            continue
        t = light_terms(light, P, N, V, material)
        D += t.f[..., None] * t.diffuse
        S += t.f[..., None] * t.specular
    return D, S


def illuminate(P: np.ndarray, N: np.ndarray, eye, material: Material, lights) -> np.ndarray:
    """Unclamped RGB intensity (..., 3) at points P with unit normals N, with C = 1."""
    D, S = illuminate_parts(P, N, eye, material, lights)
    return D + S


def _incidence(light, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """L towards the light, f_att and f_spot at every point."""
    ones = np.ones(P.shape[:-1])
    if isinstance(light, DirectionalLight):
        return np.broadcast_to(-unit(light.direction), P.shape), ones, ones
    L, dist = _unit_rows(np.asarray(light.position, dtype=np.float64) - P)
    c, l, q = light.attenuation
    with np.errstate(divide="ignore"):
        f_att = 1.0 / np.maximum(c + l * dist + q * dist * dist, np.finfo(np.float64).tiny)
    if getattr(light, "range", None) is not None:  # glTF's range window
        f_att = f_att * np.clip(1.0 - (dist / light.range) ** 4, 0.0, 1.0)
    f_spot = spot_factor(light, L) if isinstance(light, SpotLight) else ones
    return L, f_att, f_spot


def spot_factor(light: SpotLight, L: np.ndarray) -> np.ndarray:
    cos_g = np.einsum("...k,k->...", -L, unit(light.direction))
    cos_cut = math.cos(math.radians(light.cutoff))
    cos_in = math.cos(math.radians(light.inner_deg))
    f = (cos_g >= cos_cut).astype(np.float64)
    if light.exponent:
        f *= np.maximum(cos_g, 0.0) ** light.exponent
    if light.falloff == "gltf":  # KHR_lights_punctual's t², its denominator floored at 0.001
        t = np.clip((cos_g - cos_cut) / max(0.001, cos_in - cos_cut), 0.0, 1.0)
        f *= t * t
    elif cos_in > cos_cut:  # smoothstep(cos_cut, cos_in, cos_g)
        t = np.clip((cos_g - cos_cut) / (cos_in - cos_cut), 0.0, 1.0)
        f *= t * t * (3.0 - 2.0 * t)
    return f


def exposed(I: np.ndarray, render) -> np.ndarray:
    """What the clamp receives: ``render.exposure`` times the lit value, then ``render.tone_map`` (Khronos PBR
    Neutral, output_frag.glsl's ``khronos_neutral``), as the shader applies them to clamped output."""
    I = np.asarray(I, dtype=np.float64) * render.exposure
    if render.tone_map != "khronos_neutral":
        return I
    ks, kd = 0.8 - 0.04, 0.15
    x = I.min(axis=-1, keepdims=True)
    c = I - np.where(x < 0.08, x - 6.25 * x * x, 0.04)
    peak = c.max(axis=-1, keepdims=True)
    new_peak = 1.0 - (1.0 - ks) ** 2 / (peak + 1.0 - 2.0 * ks)
    g = 1.0 - 1.0 / (kd * (peak - new_peak) + 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        compressed = c * (new_peak / peak) * (1.0 - g) + new_peak * g
    return np.where(peak < ks, c, compressed)
