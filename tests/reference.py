"""An independent float64 CPU reference renderer, for the tests only.

It shares no code with shadeview's shaders or uniform builder: it ray-casts
every pixel centre (+0.5, row 0 at the top) against the triangles, takes the
nearest hit's barycentric coordinates (which are exactly the
perspective-correct interpolation weights), and evaluates the illumination
formula in float64 (README, "The illumination model"):

    I = ka·ΣIa + Σ f_att·f_spot·(kd·Ip·max(N·L,0) + ks·Ip·max(R·V,0)^n),  R = 2(N·L)N − L

with the specular term 0 where N·L <= 0, and a single clamp at the end; a material's ``illumination``
"blinn" puts N·H (H = (L + V)/|L + V|) for R·V, and "pbr" is glTF's BRDF (``combine``, ``pbr_terms``). A
material's emission E adds to that sum, untouched by the surface colour; an
unlit material is E + C·kd alone.

Two-sided lighting (``render.two_sided``): where the ray meets a facet from
behind (its winding's normal points away from the eye), the shading normal is
negated: the facet's normal for flat, the vertex normals for Gouraud (both
sides lit at the vertices), the interpolated normal for Phong. A material's
``double_sided`` overrides the scene's choice for its object, and False there
means single-sided: a ray passes through the object's back faces, as if they
were not there.

Cast shadows (a light's ``shadows``): a shadow ray goes from each point at which
the model evaluates the formula (the facet's centroid for flat, each vertex for
Gouraud, the pixel's point for Phong) towards the light, against every face of
every object; a hit between the point and the light (any distance for a
directional light) takes that light's diffuse and specular terms from the point.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
import os
import tempfile
import time
from collections import OrderedDict
from pathlib import Path

import numpy as np


def camera_rays(camera, width, height, offset=(0.5, 0.5)):
    """Ray origins (3,) and unit directions (H, W, 3) through the pixel centres, or through the point
    ``offset`` (x right, y down, in pixels) from each pixel's top-left corner."""
    eye = np.asarray(camera.eye, float)
    f = np.asarray(camera.target, float) - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, np.asarray(camera.up, float))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    t = math.tan(math.radians(camera.fov) / 2)
    x = (2 * (np.arange(width) + offset[0]) / width - 1) * t * width / height
    y = (1 - 2 * (np.arange(height) + offset[1]) / height) * t
    d = x[None, :, None] * s + y[:, None, None] * u + f
    return eye, d / np.linalg.norm(d, axis=-1, keepdims=True), f


def _raycast(positions, faces, eye, dirs, budget=1_000_000, one_sided=None, skip=None, t_min=None):
    """Nearest hit per ray: face index (-1 for none), barycentrics (.., 3), distance t.

    ``one_sided`` (bool per face): those faces are hit only from the front (their winding
    counter-clockwise as the ray sees them), like faces a GL culls. ``skip`` (bool per face):
    those faces are not there. ``t_min`` (one per ray): only hits farther than it count (the
    rest of a ray after a masked-out hit).

    Rays go in chunks of ``budget // faces`` so the (rays, faces) temporaries
    stay near 8 MB each, whatever the mesh: the suite's memory bound.
    """
    shape = dirs.shape[:-1]
    chunk = max(1, budget // max(len(faces), 1))
    d_all = dirs.reshape(-1, 3)
    tri = positions[faces]
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    face = np.full(len(d_all), -1)
    bary = np.zeros((len(d_all), 3))
    best = np.full(len(d_all), np.inf)
    tvec = eye - v0
    # Möller–Trumbore with its triple products turned about so that each is a ray against a per-face vector,
    # one (R, 3) @ (3, F) product: det = e1·(d×e2) = -d·(e1×e2), u·det = tvec·(d×e2) = d·(e2×tvec),
    # v·det = d·(tvec×e1), t·det = e2·(tvec×e1). The same numbers as the textbook's form to rounding.
    n_t = np.cross(e1, e2).T
    a_t = np.cross(e2, tvec).T
    q = np.cross(tvec, e1)  # (F, 3)
    q_t, t_num = q.T, np.einsum("fk,fk->f", e2, q)[None]
    t_min = None if t_min is None else np.asarray(t_min, float).reshape(-1)
    for start in range(0, len(d_all), chunk):
        d = d_all[start : start + chunk]
        det = -(d @ n_t)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            uu = (d @ a_t) * inv
            vv = (d @ q_t) * inv
            tt = t_num * inv
        ok = (np.abs(det) > 1e-300) & (uu >= 0) & (vv >= 0) & (uu + vv <= 1) & (tt > 0)
        if one_sided is not None:  # det = -(n·d) for the winding's normal n: > 0 where the ray sees the front
            ok &= ~one_sided[None] | (det > 0)
        if skip is not None:
            ok &= ~skip[None]
        if t_min is not None:
            ok &= tt > t_min[start : start + len(d), None]
        tt = np.where(ok, tt, np.inf)
        idx = np.argmin(tt, axis=1)
        rows = np.arange(len(d))
        hit = np.isfinite(tt[rows, idx])
        sl = slice(start, start + len(d))
        face[sl] = np.where(hit, idx, -1)
        best[sl] = tt[rows, idx]
        u_h, v_h = uu[rows, idx], vv[rows, idx]
        bary[sl] = np.where(hit[:, None], np.stack([1 - u_h - v_h, u_h, v_h], axis=1), 0)
    return face.reshape(shape), bary.reshape(shape + (3,)), best.reshape(shape)


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def illuminate(P, N, eye, material, lights, occluders=None):
    """The illumination formula at points P (.., 3) with unit normals N, in float64."""
    return combine(material, None, illuminate_parts(P, N, eye, material, lights, occluders))


def combine(material, C, parts):
    """The lit point's sums and its surface colour C (None: 1) made one intensity. The classic models:
    C·D + S. glTF's BRDF (``pbr``), whose f0 varies with base = base_color·C: c_diff·(1 − f0)·D + f0·S + B."""
    if getattr(material, "illumination", "phong") != "pbr" or getattr(material, "unlit", False):
        D, S = parts
        return (D if C is None else C * D) + S
    D, S, B = parts
    base = np.asarray(material.base_color, float) * (1.0 if C is None else C)
    m = np.asarray(material.metallic, float)[..., None]  # per texel where a metallic-roughness picture is read
    f0d = ((material.ior - 1.0) / (material.ior + 1.0)) ** 2
    # KHR_materials_specular: min(f0 · colour, 1) · factor
    f0d = np.minimum(f0d * np.asarray(getattr(material, "specular_color", (1.0, 1.0, 1.0)), float), 1.0) \
        * float(getattr(material, "specular", 1.0))
    c_diff = base * (1 - m)
    f0 = f0d * (1 - m) + base * m
    # thin glass keeps 1 − t of the diffuse part, the specular whole (its layer lets t·c_diff·T through); t per
    # texel where a transmission picture is read
    keep = 1.0 - np.asarray(getattr(material, "transmission", 0.0), float)[..., None]
    return c_diff * (1 - f0) * D * keep + f0 * S + B


# glTF's BRDF (``pbr``, the specification's Appendix B), written here from its text apart from the shaders:
# α = roughness² (floored at the package's 1e-3, shadeview/core/brdf_albedo.py's ALPHA_MIN: a perfect
# mirror's D is a delta), f = (1 − F)·c_diff/π + F·D·Vis, a punctual light adding π·f·Ip·f_att·f_spot·(N·L).
# F = f0 + (1 − f0)·s, s = (1 − |V·H|)^5, so the sums split: D = Σ π·(1/π)·(1 − s)·Ip·f·(N·L),
# S = Σ π·Dggx·Vis·(1 − s)·Ip·f·(N·L), B = the same with s; the ambient Ia adds Ia × the shipped table of the
# directional albedo's three parts (E_d, A, B), read bilinearly (its accuracy is tests/test_illumination.py's).
PBR_ALPHA_MIN = 1e-3
_ALBEDO = Path(__file__).resolve().parent.parent / "shadeview" / "core" / "brdf_albedo.npz"


@functools.lru_cache(maxsize=1)
def _albedo_table():
    with np.load(_ALBEDO) as data:
        return np.array(data["table"], float)


def albedo_parts(nv, roughness):
    """(A, B, E_d) (.., 3) at N·V, bilinear between the table's nodes (N·V and roughness from 0 to 1)."""
    tab = _albedo_table()
    n = tab.shape[0]
    x = np.clip(np.asarray(nv, float), 0, 1) * (n - 1)
    y = np.clip(np.asarray(roughness, float), 0, 1) * (n - 1)  # a number, or one a point (per texel)
    i = np.minimum(np.floor(x).astype(int), n - 2)
    j = np.minimum(np.floor(y).astype(int), n - 2)
    fx, fy = (x - i)[..., None], (y - j)[..., None]
    lo = tab[i, j] * (1 - fy) + tab[i, j + 1] * fy
    hi = tab[i + 1, j] * (1 - fy) + tab[i + 1, j + 1] * fy
    return lo * (1 - fx) + hi * fx


# KHR_materials_sheen (a ``pbr`` material with sheen_color > 0), from the extension's implementation notes and
# the Khronos Sample Renderer: f = f_sheen + f_base·(1 − max3(sheen_color)·max(E(N·V), E(N·L))), floored at 0,
# f_sheen = sheen_color·D·Vis with α = sheen_roughness² (floored as α), D = (2 + 1/α)·sin(θ_h)^(1/α)/(2π),
# Vis = min(1, 1/((1 + Λ(N·V) + Λ(N·L))·4·|N·V|·N·L)); the ambient Ia adds Ia·sheen_color·E(N·V), its base part
# scaled by 1 − max3·E(N·V). E is the shipped table (shadeview/core/sheen_albedo.npz), read bilinearly; its
# accuracy is tests/test_material_layers.py's.
_SHEEN = Path(__file__).resolve().parent.parent / "shadeview" / "core" / "sheen_albedo.npz"
_SHEEN_FITS = ((21.5473, 25.3245), (3.82987, 3.32435), (0.19823, 0.16801), (-1.97760, -1.27393),
               (-4.32054, -4.85967))


@functools.lru_cache(maxsize=1)
def _sheen_table():
    with np.load(_SHEEN) as data:
        return np.array(data["table"], float)


def sheen_E(nv, roughness):
    """E_sheen at N·V and the sheen roughness, bilinear between the table's nodes."""
    tab = _sheen_table()
    n = tab.shape[0]
    x = np.clip(np.asarray(nv, float), 0, 1) * (n - 1)
    y = min(max(float(roughness), 0.0), 1.0) * (n - 1)
    i = np.minimum(np.floor(x).astype(int), n - 2)
    j = min(int(math.floor(y)), n - 2)
    fx, fy = x - i, y - j
    lo = tab[i, j] * (1 - fy) + tab[i, j + 1] * fy
    hi = tab[i + 1, j] * (1 - fy) + tab[i + 1, j + 1] * fy
    return lo * (1 - fx) + hi * fx


def sheen_lambda(x, alpha):
    t = (1 - alpha) ** 2
    a, b, c, d, e = (lo + (hi - lo) * t for lo, hi in _SHEEN_FITS)

    def ell(y):
        return a / (1 + b * np.power(y, c)) + d * y + e
    x = np.asarray(x, float)
    return np.where(x < 0.5, np.exp(ell(np.minimum(x, 0.5))), np.exp(2 * ell(0.5) - ell(np.clip(1 - x, 0, 0.5))))


def sheen_terms(N, L, V, alpha):
    """(D, Vis) of the sheen lobe at unit vectors (.., 3), for N·L > 0."""
    Hs = L + V
    H = np.where(np.linalg.norm(Hs, axis=-1, keepdims=True) > 0, _unit(Hs), N)
    nh = np.sum(N * H, axis=-1)
    nl = np.clip(np.sum(N * L, axis=-1), 0, 1)
    nv = np.minimum(np.abs(np.sum(N * V, axis=-1)), 1)
    D = (2 + 1 / alpha) * np.maximum(1 - nh * nh, 0) ** (0.5 / alpha) / (2 * math.pi)
    den = (1 + sheen_lambda(nv, alpha) + sheen_lambda(nl, alpha)) * 4 * nv * nl
    with np.errstate(divide="ignore"):
        vis = np.minimum(1.0, 1.0 / den)
    return D, vis


# KHR_materials_clearcoat (a ``pbr`` material with clearcoat c > 0), as the extension writes it: coated =
# mix(material, D_c·Vis_c, c·F_c), F_c = 0.04 + 0.96·(1 − |N·V|)⁵, D_c and Vis_c Appendix B's at
# α_c = clearcoat_roughness² (floored as α), the shading normal; the ambient Ia adds Ia·c·F_c·(A + B) of the
# shipped table at the coat's roughness and scales the rest (base and sheen) by 1 − c·F_c.
def coat_weight(material, N, V):
    return float(material.clearcoat) * (0.04 + 0.96 * (1 - np.minimum(np.abs(np.sum(N * V, axis=-1)), 1)) ** 5)


def pbr_terms(N, L, V, alpha):
    """(D, Vis, s) of Appendix B at unit vectors (.., 3), the Heaviside factors included."""
    Hs = L + V
    H = _unit(Hs)
    H = np.where(np.linalg.norm(Hs, axis=-1, keepdims=True) > 0, H, N)
    nh, nl, nv = (np.sum(N * X, axis=-1) for X in (H, L, V))
    hl, hv = np.sum(H * L, axis=-1), np.sum(H * V, axis=-1)
    a2 = alpha * alpha
    D = np.where(nh > 0, a2 / (math.pi * (nh * nh * (a2 - 1) + 1) ** 2), 0.0)
    anl, anv = np.abs(nl), np.abs(nv)
    vis = np.where((hl > 0) & (hv > 0),
                   1.0 / ((anl + np.sqrt(a2 + (1 - a2) * anl**2)) * (anv + np.sqrt(a2 + (1 - a2) * anv**2))), 0.0)
    s = (1 - np.minimum(np.abs(hv), 1.0)) ** 5
    return D, vis, s


def _occluded(positions, faces, origins, dirs, t_max, budget=1_000_000, hole=None):
    """Whether each ray (origins, unit dirs, (N, 3)) meets a face at a distance in (eps, t_max): any hit.

    eps (10⁻⁹ of the faces' extent) keeps the point's own facet, and those meeting at its vertex, from
    hiding it; t_max is the distance to the light (inf for a directional one). ``hole(face, bary)`` (face
    indices (K,), barycentrics (K, 3)) says which hits lie in a mask's holes: those hide nothing."""
    tri = positions[faces]
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    eps = 1e-9 * max(float(np.ptp(positions, axis=0).max()), 1e-300)
    out = np.zeros(len(origins), bool)
    chunk = max(1, budget // max(len(faces), 1))
    # The textbook's tvec = o - v0 differs per ray and face; split into its two parts, every triple product is
    # again (R, 3) @ (3, F) products: u·det = (o×d)·e2 - d·(e2×v0), v·det = -(o×d)·e1 - d·(v0×e1),
    # t·det = o·(e1×e2) - e2·(v0×e1), det = -d·(e1×e2).
    n_t = np.cross(e1, e2).T
    e1_t, e2_t = e1.T, e2.T
    b_t, c_t = np.cross(e2, v0).T, np.cross(v0, e1).T
    t_off = np.einsum("fk,fk->f", e2, np.cross(v0, e1))[None]
    for start in range(0, len(origins), chunk):
        o, d, tm = origins[start:start + chunk], dirs[start:start + chunk], t_max[start:start + chunk]
        od = np.cross(o, d)
        det = -(d @ n_t)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            uu = (od @ e2_t - d @ b_t) * inv
            vv = (-(od @ e1_t) - d @ c_t) * inv
            tt = (o @ n_t - t_off) * inv
        hit = (np.abs(det) > 1e-300) & (uu >= 0) & (vv >= 0) & (uu + vv <= 1) & (tt > eps) & (tt < tm[:, None])
        if hole is not None and hit.any():
            r, f = np.nonzero(hit)
            hit[r, f] = ~hole(f, np.stack([1 - uu[r, f] - vv[r, f], uu[r, f], vv[r, f]], axis=1))
        out[start:start + chunk] = hit.any(axis=1)
    return out


def _visible(P, L, dist, need, occluders):
    """1 where the point sees the light along L (within dist), for the points in ``need``; 1 elsewhere."""
    # hole: occluded's; where: the points to trace from (a Phong frame's covered pixels)
    positions, faces, hole, *where = occluders
    if where:
        need = need & where[0]
    vis = np.ones(P.shape[:-1], bool)
    idx = np.nonzero(need)
    if len(idx[0]):
        vis[idx] = ~_occluded(positions, faces, P[idx], L[idx], dist[idx], hole=hole)
    return vis


def illuminate_parts(P, N, eye, material, lights, occluders=None):
    """The ambient + diffuse sum (which a surface colour multiplies) and the specular sum.

    ``occluders`` (positions, faces): the faces that cast the shadows of lights with ``shadows``."""
    P = np.asarray(P, float)
    ka, kd, ks = (np.asarray(getattr(material, k), float) for k in ("ka", "kd", "ks"))
    if getattr(material, "unlit", False):
        return np.broadcast_to(kd, P.shape).copy(), np.zeros(P.shape)
    model = getattr(material, "illumination", "phong")
    n = np.asarray(material.shininess, float)  # one a point where glTF's picture is read per texel
    I = np.zeros(P.shape)
    S = np.zeros(P.shape)
    B = np.zeros(P.shape)  # pbr's third sum
    V = _unit(np.asarray(eye, float) - P)
    alpha = np.maximum(np.asarray(getattr(material, "roughness", 0.5), float) ** 2, PBR_ALPHA_MIN)
    occlusion = getattr(material, "occlusion", None)  # glTF's occlusion picture, per point: the ambient's alone
    sheen = np.asarray(getattr(material, "sheen_color", (0.0, 0.0, 0.0)), float)
    sheen = sheen if model == "pbr" and sheen.max() > 0 else None
    coat = None
    if model == "pbr" and float(getattr(material, "clearcoat", 0.0)) > 0:
        coat = coat_weight(material, N, V)
        c_alpha = max(float(material.clearcoat_roughness) ** 2, PBR_ALPHA_MIN)
    if sheen is not None:
        s_rough = float(material.sheen_roughness)
        s_alpha = max(s_rough**2, PBR_ALPHA_MIN)
        E_v = sheen_E(np.minimum(np.abs(np.sum(N * V, axis=-1)), 1), s_rough)
    for light in lights:
        Ip = np.asarray(light.intensity, float)
        if light.type == "ambient" and model == "pbr":
            A_, B_, E_ = np.moveaxis(albedo_parts(np.sum(N * V, axis=-1), material.roughness), -1, 0)
            if occlusion is not None:
                Ip = Ip * np.asarray(occlusion, float)[..., None]
            if coat is not None:
                A_c, B_c, _ = np.moveaxis(albedo_parts(np.sum(N * V, axis=-1), material.clearcoat_roughness), -1, 0)
                B = B + (coat * (A_c + B_c))[..., None] * Ip
                Ip = Ip * (1 - coat)[..., None]
            if sheen is not None:
                e = sheen_E(np.sum(N * V, axis=-1), s_rough)  # N·V clamped into [0, 1] by the lookup
                B = B + e[..., None] * sheen * Ip
                Ip = Ip * np.maximum(1 - sheen.max() * e, 0)[..., None]
            I, S, B = I + E_[..., None] * Ip, S + A_[..., None] * Ip, B + B_[..., None] * Ip
            continue
        if light.type == "ambient":
            I = I + ka * Ip * (1.0 if occlusion is None else np.asarray(occlusion, float)[..., None])
            continue
        if light.type == "directional":
            d = np.asarray(light.direction, float)
            L = np.broadcast_to(-d / np.linalg.norm(d), P.shape)
            f = np.ones(P.shape[:-1])
            dist = np.full(P.shape[:-1], np.inf)
        else:
            D = np.asarray(light.position, float) - P
            dist = np.linalg.norm(D, axis=-1)
            L = _unit(D)
            c, l, q = light.attenuation
            f = 1.0 / (c + l * dist + q * dist**2)
            if getattr(light, "range", None) is not None:  # KHR_lights_punctual's window
                f = f * np.clip(1 - (dist / light.range) ** 4, 0, 1)
            if light.type == "spot":
                axis = np.asarray(light.direction, float)
                cos_g = np.sum(-L * axis / np.linalg.norm(axis), axis=-1)
                cc = math.cos(math.radians(light.cutoff))
                inner = light.cutoff if light.inner is None else light.inner
                ci = math.cos(math.radians(inner))
                spot = np.where(cos_g >= cc, 1.0, 0.0)
                if light.exponent:
                    spot = spot * np.maximum(cos_g, 0) ** light.exponent
                if getattr(light, "falloff", "smoothstep") == "gltf":  # the extension's reference code
                    x = np.clip((cos_g - cc) / max(0.001, ci - cc), 0, 1)
                    spot = spot * x * x
                elif ci > cc:
                    x = np.clip((cos_g - cc) / (ci - cc), 0, 1)
                    spot = spot * x * x * (3 - 2 * x)
                f = f * spot
        ndotl = np.sum(N * L, axis=-1)
        lit = ndotl > 0
        if occluders is not None and getattr(light, "shadows", False):
            lit = lit & _visible(P, np.ascontiguousarray(L), dist, lit & (f > 0), occluders)
        if model == "pbr":
            Dg, vis, s = pbr_terms(N, L, V, alpha)
            w = np.where(lit, f * np.maximum(ndotl, 0), 0.0)
            if coat is not None:
                Dc, vis_c, _ = pbr_terms(N, L, V, c_alpha)
                B = B + (math.pi * coat * Dc * vis_c * w)[..., None] * Ip
                w = w * (1 - coat)
            if sheen is not None:
                Ds, Vs = sheen_terms(N, L, V, s_alpha)
                B = B + (math.pi * Ds * Vs * w)[..., None] * sheen * Ip
                E_l = sheen_E(np.clip(ndotl, 0, 1), s_rough)
                w = w * np.maximum(1 - sheen.max() * np.maximum(E_v, E_l), 0)
            spec = math.pi * Dg * vis * w
            I = I + ((1 - s) * w)[..., None] * Ip
            S = S + (spec * (1 - s))[..., None] * Ip
            B = B + (spec * s)[..., None] * Ip
            continue
        if model == "blinn":  # Blinn–Phong: N·H for R·V, H = (L + V)/|L + V|, the same exponent
            Hs = L + V
            H = np.where(np.linalg.norm(Hs, axis=-1, keepdims=True) > 0, _unit(Hs), N)
            rv = np.maximum(np.sum(N * H, axis=-1), 0)
        else:
            R = 2 * ndotl[..., None] * N - L
            rv = np.maximum(np.sum(R * V, axis=-1), 0)
        spec = np.where(n == 0, 1.0, rv**n)  # 0^0 = 1
        I = I + np.where(lit[..., None], f[..., None] * kd * Ip * np.maximum(ndotl, 0)[..., None], 0.0)
        S = S + np.where(lit[..., None], f[..., None] * ks * Ip * spec[..., None], 0.0)
    if model == "pbr":
        return I, S, B
    return I, S


def exposed(img, render):
    """``render.exposure`` times the lit picture, then ``render.tone_map`` (Khronos PBR Neutral, from its
    specification's formulas), as the shader does before its clamp (unclamped output takes neither)."""
    img = img * getattr(render, "exposure", 1.0)
    if getattr(render, "tone_map", "none") != "khronos_neutral":
        return img
    ks, kd, f90 = 0.8 - 0.04, 0.15, 0.04
    x = img.min(axis=-1, keepdims=True)
    f = np.where(x <= 2 * f90, x - x * x / (4 * f90), f90)
    c = img - f
    p = c.max(axis=-1, keepdims=True)
    pn = 1 - (1 - ks) ** 2 / (p + 1 - 2 * ks)
    g = 1 / (kd * (p - pn) + 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        compressed = c * (pn / p) * g + pn * (1 - g)
    return np.where(p <= ks, c, compressed)


def managed(scene) -> bool:
    """Whether the scene manages colour: its render.srgb where set, else whether an object's file is glTF's."""
    said = getattr(scene.render, "srgb", False)
    if said is not None:
        return bool(said)
    return any(getattr(o, "linear_workflow", False) for o in getattr(scene, "objects", ()) or ())


def srgb_decode(c):
    """The sRGB standard's decoding curve (IEC 61966-2-1), written out here, apart from the package's."""
    c = np.asarray(c, float)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def srgb_encode(c):
    """The sRGB standard's encoding curve, the inverse of ``srgb_decode``."""
    c = np.asarray(c, float)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def _parts(scene):
    """(mesh, material, texture) of each object, in order; a one-mesh scene is one part. A material whose
    colours are sRGB-coded (MTL's) has them decoded where the scene manages colour. An object's instances
    are expanded here (``expand_instances``), so the ray cast sees every copy."""
    objects = getattr(scene, "objects", None) or ()
    if not objects:
        return [(scene.mesh, _lighting_material(scene.material, managed(scene)), None)]
    return [(expand_instances(o.mesh, getattr(o, "instances", None)),
             _lighting_material(o.material if o.material is not None else scene.material, managed(scene)),
             getattr(o, "texture", None)) for o in objects]


def _lighting_material(m, manage):
    if not manage or getattr(m, "color_space", "linear") != "srgb":
        return m
    colours = {k: tuple(srgb_decode(getattr(m, k))) for k in ("ka", "kd", "ks", "ke", "base_color")
               if hasattr(m, k)}
    return dataclasses.replace(m, color_space="linear", **colours)


class _Copies:
    """A mesh's arrays copied once per instance: what the reference reads of a mesh."""

    def __init__(self, positions, faces, vertex_normals, colors, uvs, uvs2, color_space):
        self.positions, self.faces, self.vertex_normals, self.colors, self.uvs = (
            positions, faces, vertex_normals, colors, uvs)
        self.uvs2, self.color_space = uvs2, color_space


def expand_instances(mesh, instances):
    """The mesh once per (4, 4) model matrix M = [A | t], in float64: positions A·p + t, normals
    inv(A)^T·n made unit, and the winding of a copy whose A mirrors (det A < 0) reversed, as glTF
    says of a mirroring node, so that its faces keep facing out. The mesh itself without instances."""
    if instances is None:
        return mesh
    copies = []
    for k, m in enumerate(np.asarray(instances, float)):
        a, t = m[:3, :3], m[:3, 3]
        p = mesh.positions @ a.T + t
        n = _unit(mesh.vertex_normals @ np.linalg.inv(a))  # rows: (inv(A)^T n)^T = n^T inv(A)
        f = mesh.faces[:, [0, 2, 1]] if np.linalg.det(a) < 0 else mesh.faces
        copies.append((p, f + k * len(mesh.positions), n))
    tile = lambda a: None if a is None else np.concatenate([a] * len(copies))  # noqa: E731
    return _Copies(np.concatenate([c[0] for c in copies]), np.concatenate([c[1] for c in copies]),
                   np.concatenate([c[2] for c in copies]), tile(getattr(mesh, "colors", None)),
                   tile(getattr(mesh, "uvs", None)), tile(getattr(mesh, "uvs2", None)),
                   getattr(mesh, "color_space", "linear"))


def render_reference(scene, shading, width=None, height=None, clamp=True):
    """(image (H, W, 3), covered mask (H, W), face index, depth along the view axis).

    Several objects are ray-cast together (their faces numbered one after
    another, in order), so the nearest surface wins whichever object holds it;
    each pixel is then shaded with its own object's material.

    Alpha: opacity = the material's alpha × the diffuse texture's alpha (linear,
    bilinear at level 0). A ``mask`` material's hit whose opacity is below its
    cut-off (``opacity < alpha_cutoff``, the shader's comparison) is not there: the
    ray goes on past it. ``blend`` objects are left out of that opaque scene; then
    each blended object's nearest surface in front of it is shaded (clamped, as
    the shader clamps before the blender) and laid over it, the farthest first, by
    its opacity: c·a + behind·(1 − a). That is exact for objects that do not
    overlap in depth, which is what the renderer's back-to-front sort of whole
    objects assumes; layers within one object are not composited (one per object).
    """
    parts = _parts(scene)
    width = width or scene.render.width
    height = height or scene.render.height
    eye, dirs, forward = camera_rays(scene.camera, width, height)
    offsets = np.cumsum([0] + [len(m.positions) for m, _, _ in parts])
    p = np.concatenate([m.positions for m, _, _ in parts])
    faces = np.concatenate([m.faces + off for (m, _, _), off in zip(parts, offsets)])
    normals = np.concatenate([m.vertex_normals for m, _, _ in parts])
    owner = np.concatenate([np.full(len(m.faces), k) for k, (m, _, _) in enumerate(parts)])
    single = np.array([getattr(mat, "double_sided", None) is False for _, mat, _ in parts])
    modes = np.array([getattr(mat, "alpha_mode", "opaque") for _, mat, _ in parts])
    # Thin glass (a lit pbr material with transmission t > 0) is a layer like a blended one: laid over what is
    # behind as c·a + behind·(1 − a + a·t·c_diff·T), a 1 unless it also blends (transmission_frag.glsl).
    modes = np.where([_glass(mat) and m != "mask" for (_, mat, _), m in zip(parts, modes)], "blend", modes)
    uvs = np.concatenate([m.uvs if m.uvs is not None else np.zeros((len(m.positions), 2)) for m, _, _ in parts])
    cast = dict(one_sided=single[owner] if single.any() else None)
    blended = modes[owner] == "blend"
    face, bary, t = _raycast(p, faces, eye, dirs, skip=blended if blended.any() else None, **cast)
    while (modes == "mask").any():  # past the masked-out hits, until every ray meets a kept one or nothing
        gone = _masked_out(parts, owner, faces, offsets, face, bary)
        if not gone.any():
            break
        f2, b2, t2 = _raycast(p, faces, eye, dirs, skip=blended if blended.any() else None,
                             t_min=np.where(gone, t, np.inf), **cast)
        face, bary, t = np.where(gone, f2, face), np.where(gone[..., None], b2, bary), np.where(gone, t2, t)
    covered = face >= 0
    shade = lambda face, bary: _shade_hits(scene, shading, parts, p, faces, normals, owner, offsets, uvs, face, bary,
                                           dirs, eye, clamp)
    img = shade(face, bary)
    bg = np.asarray(scene.render.background, float)
    if clamp:  # the background obeys the same clamp and encoding
        bg = np.clip(bg, 0, 1)
        if managed(scene):
            bg = srgb_encode(bg)
    img = np.where(covered[..., None], img, bg)
    layers = []
    for k in np.flatnonzero(modes == "blend"):
        fk, bk, tk = _raycast(p, faces, eye, dirs, skip=owner != k, **cast)
        seen = (fk >= 0) & (tk < t)
        opacity = _opacity(parts[k], faces[np.maximum(fk, 0)] - offsets[k], bk)
        if getattr(parts[k][1], "alpha_mode", "opaque") != "blend":
            opacity = np.ones_like(opacity)
        through = _let_through(scene, parts[k], faces[np.maximum(fk, 0)] - offsets[k], bk, shading,
                               _material_maps(scene)[k])
        layers.append((np.where(seen, tk, -np.inf), shade(fk, bk), np.where(seen, opacity, 0.0), fk, through))
    if layers:
        ts = np.stack([x[0] for x in layers])
        for rank in np.argsort(-ts, axis=0, kind="stable"):  # the farthest layer first, per pixel
            pick = lambda a: np.take_along_axis(np.stack(a), rank[None, ..., None] if a[0].ndim == 3 else rank[None],
                                                axis=0)[0]
            c, a = pick([x[1] for x in layers]), pick([x[2] for x in layers])[..., None]
            img = c * a + img * (1 - a + a * pick([x[4] for x in layers]))
            if clamp:  # glass adds behind to a clamped colour: the target (float or 8-bit) clamps the sum
                img = np.minimum(img, 1.0)
        near = np.where(np.isfinite(ts), ts, np.inf)  # the nearest layer gives the facet index and depth
        nearest = np.argmin(near, axis=0)
        in_front = np.isfinite(near.min(axis=0))
        face = np.where(in_front, np.take_along_axis(np.stack([x[3] for x in layers]), nearest[None], 0)[0], face)
        t = np.where(in_front, near.min(axis=0), t)
        covered = covered | in_front
    depth = np.where(covered, t * np.sum(dirs * forward, axis=-1), 0.0)
    return img, covered, face, depth


def render_supersampled(scene, shading, positions, width=None, height=None):
    """The multisampled picture of an opaque scene, as the GL defines it: each sample (``positions``, (x, y)
    in pixels from the pixel's top-left corner, y down) takes the nearest facet along its own ray, and that
    facet's colour as shaded at the pixel centre (the facet's plane met by the centre's ray: barycentrics
    outside [0, 1] are the GL's extrapolation; no centroid, no per-sample shading); the pixel is the mean
    of its samples, the background where a sample meets nothing. Returns (image, samples covered (H, W))."""
    parts = _parts(scene)
    width = width or scene.render.width
    height = height or scene.render.height
    eye, centre, forward = camera_rays(scene.camera, width, height)
    offsets = np.cumsum([0] + [len(m.positions) for m, _, _ in parts])
    p = np.concatenate([m.positions for m, _, _ in parts])
    faces = np.concatenate([m.faces + off for (m, _, _), off in zip(parts, offsets)])
    normals = np.concatenate([m.vertex_normals for m, _, _ in parts])
    owner = np.concatenate([np.full(len(m.faces), k) for k, (m, _, _) in enumerate(parts)])
    uvs = np.concatenate([m.uvs if m.uvs is not None else np.zeros((len(m.positions), 2)) for m, _, _ in parts])
    near = _in_view(p, faces, scene.camera, width, height)  # the faces no ray of the frame can meet are left out of the cast
    bg = np.clip(np.asarray(scene.render.background, float), 0, 1)
    if managed(scene):
        bg = srgb_encode(bg)
    img = np.zeros((height, width, 3))
    count = np.zeros((height, width), int)
    for offset in positions:
        _, dirs, _ = camera_rays(scene.camera, width, height, offset)
        hit, _, _ = _raycast(p, faces[near], eye, dirs)
        face = np.where(hit >= 0, np.flatnonzero(near)[np.maximum(hit, 0)], -1)
        bary = _plane_bary(p, faces, face, eye, centre)
        shaded = _shade_hits(scene, shading, parts, p, faces, normals, owner, offsets, uvs, face, bary, centre, eye,
                             True)
        img += np.where((face >= 0)[..., None], shaded, bg)
        count += face >= 0
    return img / len(positions), count


def _in_view(p, faces, camera, width, height):
    """Faces not wholly outside one side plane of the frame's frustum (its corners, not its pixel centres)."""
    eye = np.asarray(camera.eye, float)
    corner = lambda x, y, row, col: camera_rays(camera, width, height, (x, y))[1][row, col]  # noqa: E731
    tl, tr, br, bl = corner(0, 0, 0, 0), corner(1, 0, 0, -1), corner(1, 1, -1, -1), corner(0, 1, -1, 0)
    middle = _unit(tl + tr + br + bl)
    keep = np.ones(len(faces), bool)
    for a, b in ((tl, tr), (tr, br), (br, bl), (bl, tl)):
        n = np.cross(a, b)
        n = n if np.dot(n, middle) > 0 else -n
        side = (p - eye) @ _unit(n)  # > 0 inside
        keep &= ~np.all(side[faces] < 0, axis=1)
    return keep


def _plane_bary(p, faces, face, eye, dirs):
    """Barycentrics of each ray's meeting with its facet's plane (0 where ``face`` is -1), unbounded."""
    tri = p[faces[np.maximum(face, 0)]]
    v0, e1, e2 = tri[..., 0, :], tri[..., 1, :] - tri[..., 0, :], tri[..., 2, :] - tri[..., 0, :]
    q = np.cross(dirs, e2)
    det = np.sum(e1 * q, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(np.abs(det) > 1e-300, 1.0 / det, 0.0)
    tvec = eye - v0
    u = np.sum(tvec * q, axis=-1) * inv
    v = np.sum(dirs * np.cross(tvec, e1), axis=-1) * inv
    bary = np.stack([1 - u - v, u, v], axis=-1)
    return np.where((face >= 0)[..., None], bary, 0.0)


def _glass(material) -> bool:
    return (getattr(material, "illumination", "phong") == "pbr" and not getattr(material, "unlit", False)
            and float(getattr(material, "transmission", 0.0)) > 0.0)


def _let_through(scene, part, tri, bary, shading="phong", maps=None):
    """What thin glass lets through of what is behind, per pixel and channel: t·c_diff·T, c_diff =
    base_color·C·(1 − metallic), T = attenuation_color^(thickness/attenuation_distance) (1 at distance 0);
    0 for any other part. ``maps``: the part's MaterialMaps, whose transmission (R) and thickness (G) pictures
    make t and the thickness per texel, read where ``shading`` evaluates (``_glass_texels``)."""
    mesh, material, texture = part
    if not _glass(material):
        return np.zeros((*bary.shape[:-1], 3))
    C = _surface_color(mesh, texture, tri, bary, managed(scene))
    C = 1.0 if C is None else C
    T = np.ones(3)
    if material.attenuation_distance > 0 and material.thickness > 0:
        T = np.asarray(material.attenuation_color, float) ** (material.thickness / material.attenuation_distance)
    t = float(material.transmission)
    if maps and (maps.transmission is not None or maps.thickness is not None):
        texels = _glass_texels(material, maps, mesh, np.clip(tri, 0, len(mesh.positions) - 1), bary, shading)
        t = np.asarray(texels.transmission, float)[..., None]
        if getattr(texels, "depth", None) is not None:
            T = volume_tint_at(material, texels.depth)
    through = t * np.asarray(material.base_color, float) * C * (1 - material.metallic) * T
    return np.broadcast_to(through, (*bary.shape[:-1], 3))


def volume_tint_at(material, depth):
    """T = attenuation_color^depth per point (.., 3), depth = thickness·G/attenuation_distance: 1 where the
    depth is 0 whatever the colour, 0 where a channel is 0 < depth (numpy's 0**0 = 1 and 0**x = 0)."""
    return np.asarray(material.attenuation_color, float) ** np.asarray(depth, float)[..., None]


def _glass_texels(material, maps, mesh, tri, bary, shading):
    """Thin glass's t and depth (a ``_Texel``) at each pixel of one part, read where the model evaluates: at
    the facet's centroid (flat), at each vertex and interpolated as the GL interpolates the varyings
    (Gouraud), at the pixel's own texture coordinates (Phong)."""
    uvs = mesh.uvs if mesh.uvs is not None else np.zeros((len(mesh.positions), 2))
    uvs2 = getattr(mesh, "uvs2", None)
    uvs2 = uvs2 if uvs2 is not None else uvs
    if shading == "flat":
        texels = texel_material(material, maps, uvs[tri].mean(axis=-2), uvs2[tri].mean(axis=-2))
        return texels
    if shading == "gouraud":
        at = texel_material(material, maps, uvs, uvs2)
        values = {name: np.einsum("hwk,hwk->hw", bary, np.asarray(getattr(at, name), float)[tri])
                  for name in ("transmission", "depth") if np.ndim(getattr(at, name, None)) == 1}
        return _Texel(material, **values)
    return texel_material(material, maps, np.einsum("hwk,hwkc->hwc", bary, uvs[tri]),
                          np.einsum("hwk,hwkc->hwc", bary, uvs2[tri]))


def _opacity(part, tri, bary):
    """Opacity per pixel of one part: its material's alpha × its texture's alpha (linear, bilinear)."""
    mesh, material, texture = part
    a = np.full(bary.shape[:-1], float(getattr(material, "alpha", 1.0)))
    alpha = getattr(texture, "alpha", None) if texture is not None else None
    if alpha is not None:
        tri = np.clip(tri, 0, len(mesh.positions) - 1)
        read = mesh.uvs2 if getattr(texture, "uv_set", 0) == 1 else mesh.uvs  # the set the texture reads
        uv = np.einsum("hwk,hwkc->hwc", bary, read[tri])
        a = a * sample_bilinear(texture, uv, decode=False, image=alpha[..., None])[..., 0]
    return a


def _holes(parts, owner, faces, offsets):
    """occluded's ``hole`` for these parts: a hit in a mask's hole (None where no part is a mask)."""
    if not any(getattr(m, "alpha_mode", "opaque") == "mask" for _, m, _ in parts):
        return None
    return lambda f, bary: _masked_out(parts, owner, faces, offsets, f[None], bary[None])[0]


def _masked_out(parts, owner, faces, offsets, face, bary):
    """Rays whose hit lies on a mask material where its opacity is below the cut-off."""
    gone = np.zeros(face.shape, bool)
    hit = np.maximum(face, 0)
    for k, part in enumerate(parts):
        if getattr(part[1], "alpha_mode", "opaque") != "mask":
            continue
        mine = (face >= 0) & (owner[hit] == k)
        opacity = _opacity(part, faces[hit] - offsets[k], bary)
        gone |= mine & (opacity < float(part[1].alpha_cutoff))
    return gone


def _shade_hits(scene, shading, parts, p, faces, normals, owner, offsets, uvs, face, bary, dirs, eye, clamp):
    """Each hit shaded with its own object's material, clamped where asked."""
    covered = face >= 0
    hit = np.maximum(face, 0)
    img = np.zeros(dirs.shape)
    bumps = _normal_maps(scene)
    uvs2 = np.concatenate([m.uvs2 if getattr(m, "uvs2", None) is not None else np.zeros((len(m.positions), 2))
                           for m, _, _ in parts])
    for k, (mesh, material, texture) in enumerate(parts):
        mine = covered & (owner[hit] == k)
        if mine.any() or k == 0:
            color = _surface_color(mesh, texture, faces[hit] - offsets[k], bary, managed(scene))
            bump = None if bumps[k][0] is None or shading != "phong" else (*bumps[k][:2], uvs)
            maps = _material_maps(scene)[k]
            texel = (maps, uvs, uvs2) if maps and not getattr(material, "unlit", False) else None
            # Other objects' pixels are dropped below: shading them as misses spares their shadow rays.
            shaded = _shade(p, faces, normals, np.where(mine, face, -1), bary, dirs, eye, material, scene, shading,
                            color, bump, _holes(parts, owner, faces, offsets), texel)
            if bumps[k][2] is not None:  # E = ke · the emission map's texel, where _shade added ke alone
                ke = np.asarray(material.ke, float)
                read = uvs2 if getattr(bumps[k][2], "uv_set", 0) == 1 else uvs
                glow = sample_bilinear(bumps[k][2], np.einsum("hwk,hwkc->hwc", bary, read[faces[hit]]),
                                       decode=managed(scene))
                shaded = shaded - ke + ke * glow
            img = np.where(mine[..., None], shaded, img)
    if clamp:  # one clamp, then a colour-managed scene's output encoding: each layer before it is blended
        img = np.clip(exposed(img, scene.render), 0, 1)
        if managed(scene):
            img = srgb_encode(img)
    return img


def _normal_maps(scene):
    """(normal map, scale, emission map) of each part, (None, 1, None) where it has none."""
    objects = getattr(scene, "objects", None) or ()
    if not objects:
        return [(None, 1.0, None)]
    return [(getattr(o, "normal_map", None), getattr(o, "normal_scale", 1.0), getattr(o, "emission_map", None))
            for o in objects]


def _material_maps(scene):
    """Each part's glTF material pictures (metallic-roughness, occlusion: a MaterialMaps), or None."""
    objects = getattr(scene, "objects", None) or ()
    return [getattr(o, "material_maps", None) for o in objects] or [None]


class _Texel:
    """A material whose metallic, roughness and occlusion are given one a point (arrays), the rest its own."""

    def __init__(self, material, **values):
        self._material = material
        self.__dict__.update(values)

    def __getattr__(self, name):
        return getattr(self._material, name)


def texel_material(material, maps, uv, uv2):
    """``material`` at the points whose texture coordinates are uv and uv2 (.., 2): the metallic-roughness
    picture's B and G times the factors, and the occlusion 1 + strength·(R − 1), each picture read as stored
    (half floats) with GL's LINEAR filter at level 0, which is what the GL reads where the picture is
    magnified, and what textureLod reads at level 0 in a vertex stage (flat, Gouraud)."""
    values = {}
    if maps.metallic_roughness is not None:
        t = maps.metallic_roughness
        mr = sample_bilinear(t, uv2 if t.uv_set == 1 else uv, decode=False)
        values.update(metallic=float(material.metallic) * mr[..., 2], roughness=float(material.roughness) * mr[..., 1])
        if getattr(material, "illumination", "phong") != "pbr":
            values.update(_classic_texel(material, values["metallic"], values["roughness"]))
    if maps.occlusion is not None:
        t = maps.occlusion
        r = sample_bilinear(t, uv2 if t.uv_set == 1 else uv, decode=False)[..., 0]
        values["occlusion"] = 1.0 + float(maps.occlusion_strength) * (r - 1.0)
    # Thin glass's, where the material transmits as the GL draws it (a cut-out's glass stays opaque): t = factor·R,
    # and the depth thickness·G/attenuation_distance that T raises the attenuation colour to (only where it tints).
    glass = _glass(material) and getattr(material, "alpha_mode", "opaque") != "mask"
    if glass and getattr(maps, "transmission", None) is not None:
        t = maps.transmission
        values["transmission"] = float(material.transmission) * sample_bilinear(
            t, uv2 if t.uv_set == 1 else uv, decode=False)[..., 0]
    if glass and getattr(maps, "thickness", None) is not None and material.attenuation_distance > 0 \
            and material.thickness > 0:
        t = maps.thickness
        g = sample_bilinear(t, uv2 if t.uv_set == 1 else uv, decode=False)[..., 1]
        values["depth"] = float(material.thickness) * g / float(material.attenuation_distance)
    return _Texel(material, **values)


def _classic_texel(material, metallic, roughness):
    """The classic model's kd, ks and n of glTF's factors at each texel, as the README's mapping table
    derives them: kd = b·(1 − m), ks = 0.04·(1 − m) + b·m, n = (2/α² − 2)/4 at α = r², within [1, 10⁴]."""
    b = np.asarray(material.base_color, float)
    m = np.clip(metallic, 0.0, 1.0)[..., None]
    r = np.clip(roughness, 0.0, 1.0)
    alpha2 = np.maximum(r**4, 1e-8)
    return {"kd": b * (1 - m), "ks": 0.04 * (1 - m) + b * m, "shininess": np.clip((2 / alpha2 - 2) / 4, 1.0, 1e4)}


def bent_normals(N, p, uvs, faces, tri_index, bary, normal_map, scale):
    """Phong's normal bent by a tangent-space normal map at each pixel (.., 3).

    The frame: T and B are the hit facet's dP/du and dP/dv (exact for its affine
    parametrisation), T made orthogonal to N, B = ±(N × T) on B's side; the map
    read bilinearly at level 0 with no colour decoding, n = 2·texel − 1, n.xy × scale.
    """
    f = faces[tri_index]
    e1, e2 = p[f[..., 1]] - p[f[..., 0]], p[f[..., 2]] - p[f[..., 0]]
    d1, d2 = uvs[f[..., 1]] - uvs[f[..., 0]], uvs[f[..., 2]] - uvs[f[..., 0]]
    det = d1[..., 0] * d2[..., 1] - d2[..., 0] * d1[..., 1]
    r = np.divide(1.0, det, out=np.zeros_like(det), where=np.abs(det) > 1e-300)[..., None]
    dpdu = (e1 * d2[..., 1:2] - e2 * d1[..., 1:2]) * r
    dpdv = (e2 * d1[..., 0:1] - e1 * d2[..., 0:1]) * r
    T = _unit(dpdu - N * np.sum(N * dpdu, axis=-1, keepdims=True))
    side = np.where(np.sum(np.cross(N, T) * dpdv, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    B = side * np.cross(N, T)
    uv = np.einsum("hwk,hwkc->hwc", bary, uvs[f])
    n = sample_bilinear(normal_map, uv, decode=False) * 2.0 - 1.0
    n[..., :2] *= scale
    return _unit(T * n[..., :1] + B * n[..., 1:2] + N * n[..., 2:3])


def _surface_color(mesh, texture, tri, bary, manage=False):
    """C per pixel: vertex colours interpolated with the exact (perspective) weights,
    times the texel sampled bilinearly at level 0; None when neither. Where the scene
    manages colour (``manage``), sRGB-coded vertex colours are decoded at the vertices
    and texels before they are filtered; elsewhere both are taken as stored."""
    colors, uvs = getattr(mesh, "colors", None), getattr(mesh, "uvs", None)
    if texture is not None and getattr(texture, "uv_set", 0) == 1:  # the picture reads the second set
        uvs = mesh.uvs2
    if colors is None and texture is None:
        return None
    if colors is not None and manage and getattr(mesh, "color_space", "linear") == "srgb":
        colors = srgb_decode(colors)
    tri = np.clip(tri, 0, len(mesh.positions) - 1)  # pixels of other objects: any index, their result is dropped
    C = np.ones(bary.shape)
    if colors is not None:
        C = C * np.einsum("hwk,hwkc->hwc", bary, colors[tri])
    if texture is not None:
        C = C * sample_bilinear(texture, np.einsum("hwk,hwkc->hwc", bary, uvs[tri]), decode=manage)
    return C


def sample_bilinear(texture, uv, decode=True, image=None):
    """GL's LINEAR filter on level 0 of an 8-bit picture: decoded from sRGB (``decode``, an sRGB texture),
    or taken as stored (then uploaded as half floats), then the four nearest texel centres weighed.
    ``image`` reads another picture of the texture's size and wraps instead (its alpha), as stored.
    Texture row 0 is the picture's top and v = 0 its bottom; texel (i, j) has its
    centre at ((i + 0.5) / W, (j + 0.5) / H) counted from the bottom left.
    """
    img = np.asarray(texture.image if image is None else image, float) / 255.0
    if image is not None:  # an alpha channel: linear, never decoded
        pass
    elif not decode:  # pictures taken as stored (normal maps too) are uploaded as half floats: the GL filters those
        img = img.astype(np.float16).astype(float)
    else:
        img = srgb_decode(img)
    lin = img[::-1]  # row 0 = bottom
    h, w = lin.shape[:2]

    def axis(coord, size, wrap):
        x = coord * size - 0.5
        i0 = np.floor(x).astype(int)
        frac = x - i0
        idx = np.stack([i0, i0 + 1])
        if wrap == "repeat":
            idx = np.mod(idx, size)
        elif wrap == "mirror":  # GL's MIRRORED_REPEAT: every other copy of the picture reversed
            idx = np.mod(idx, 2 * size)
            idx = np.where(idx < size, idx, 2 * size - 1 - idx)
        else:
            idx = np.clip(idx, 0, size - 1)
        return idx, frac

    (ix, fx), (iy, fy) = axis(uv[..., 0], w, texture.wrap_u), axis(uv[..., 1], h, texture.wrap_v)
    fx, fy = fx[..., None], fy[..., None]
    top = lin[iy[0], ix[0]] * (1 - fx) + lin[iy[0], ix[1]] * fx
    bottom = lin[iy[1], ix[0]] * (1 - fx) + lin[iy[1], ix[1]] * fx
    return top * (1 - fy) + bottom * fy


def _shade(p, faces, vertex_normals, face, bary, dirs, eye, mat, scene, shading, color=None, bump=None, hole=None,
           texel=None):
    """Every pixel shaded with one material (the caller keeps those of its object):
    I = C·D + S, with D the ambient + diffuse sum and S the specular sum; ``hole``: occluded's, for the
    shadow rays; ``texel``: (MaterialMaps, uvs, uvs2), glTF's pictures read where the model evaluates
    (the facet's centroid, each vertex, each pixel), the metallic that combines the sums with it."""
    lights = scene.lights
    hit = np.maximum(face, 0)
    tri = faces[hit]
    occluders = (p, faces, hole) if any(getattr(light, "shadows", False) for light in lights) else None
    fn = _unit(np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]]))
    two_sided = getattr(scene.render, "two_sided", False)
    if getattr(mat, "double_sided", None) is not None:
        two_sided = mat.double_sided
    back = (two_sided & (np.sum(fn[hit] * dirs, axis=-1) > 0))[..., None]  # the ray meets the facet from behind
    lit = mat  # the material the sums are evaluated with; ``mat`` combines them
    if texel is not None:
        maps, uvs, uvs2 = texel
        # the metallic and thin glass's t travel from where they are read to where the sums are combined
        carried = ("metallic", "transmission")
        if shading == "flat":  # at the centroid: its UVs the corners' mean (affine across the facet)
            lit = texel_material(mat, maps, uvs[faces].mean(axis=1), uvs2[faces].mean(axis=1))
            values = {name: np.asarray(getattr(lit, name, 0.0), float) for name in carried}
            mat = _Texel(mat, **{name: v[hit] if v.ndim else v for name, v in values.items()})
        elif shading == "gouraud":  # at each vertex; the metallic interpolated as the GL does
            lit = texel_material(mat, maps, uvs, uvs2)
            values = {name: np.asarray(getattr(lit, name, 0.0), float) for name in carried}
            mat = _Texel(mat, **{name: np.einsum("hwk,hwk->hw", bary, v[tri]) if v.ndim else v
                                 for name, v in values.items()})
        else:
            lit = mat = texel_material(mat, maps, np.einsum("hwk,hwkc->hwc", bary, uvs[tri]),
                                       np.einsum("hwk,hwkc->hwc", bary, uvs2[tri]))
    if shading == "flat":
        centroid = p[faces].mean(axis=1)
        parts = [x[hit] for x in illuminate_parts(centroid, fn, eye, lit, lights, occluders)]
        if two_sided:
            behind = [x[hit] for x in illuminate_parts(centroid, -fn, eye, lit, lights, occluders)]
            parts = [np.where(back, b, x) for x, b in zip(parts, behind)]
    elif shading == "gouraud" and texel is not None and color is None:
        # No surface colour: the intensity itself is combined at each vertex, with its own metallic, and
        # interpolated (lit_pars.glsl's v_intensity); with one, the sums and the metallic travel apart.
        def combined(normals):
            return np.einsum("hwk,hwkc->hwc", bary, combine(lit, None, illuminate_parts(p, normals, eye, lit, lights,
                                                                                        occluders))[tri])
        I = combined(vertex_normals)
        if two_sided:
            I = np.where(back, combined(-vertex_normals), I)
        return np.asarray(getattr(mat, "ke", (0.0, 0.0, 0.0)), float) + I
    elif shading == "gouraud":
        def at_pixels(normals):
            return [np.einsum("hwk,hwkc->hwc", bary, x[tri])
                    for x in illuminate_parts(p, normals, eye, lit, lights, occluders)]
        parts = at_pixels(vertex_normals)
        if two_sided:
            parts = [np.where(back, b, x) for x, b in zip(parts, at_pixels(-vertex_normals))]
    else:
        P = np.einsum("hwk,hwkc->hwc", bary, p[tri])
        N = _unit(np.einsum("hwk,hwkc->hwc", bary, vertex_normals[tri]))
        if bump is not None:
            normal_map, scale, uvs = bump
            N = bent_normals(N, p, uvs, faces, hit, bary, normal_map, scale)
        covered = face >= 0  # shadow rays only from the points a pixel shows
        P = np.where(covered[..., None], P, 0.0)
        parts = illuminate_parts(P, np.where(back, -N, N), eye, lit, lights,
                                 None if occluders is None else (*occluders, covered))
    return np.asarray(getattr(mat, "ke", (0.0, 0.0, 0.0)), float) + combine(mat, color, parts)


def sphere_hits(camera, width, height, center=(0, 0, 0), radius=1.0):
    """The pixel centres' nearest hits on the exact sphere: covered mask (H, W), points and unit normals (H, W, 3)."""
    eye, dirs, _ = camera_rays(camera, width, height)
    oc = eye - np.asarray(center, float)
    b = np.einsum("hwk,k->hw", dirs, oc)
    disc = b * b - (oc @ oc - radius * radius)
    covered = disc >= 0
    t = -b - np.sqrt(np.maximum(disc, 0))
    P = eye + t[..., None] * dirs
    return covered, P, (P - np.asarray(center, float)) / radius


def sphere_truth(scene, width=None, height=None, center=(0, 0, 0), radius=1.0):
    """The exact sphere ray-cast with analytic normals and Phong's formula per pixel."""
    width = width or scene.render.width
    height = height or scene.render.height
    covered, P, N = sphere_hits(scene.camera, width, height, center, radius)
    img = np.clip(illuminate(P, N, np.asarray(scene.camera.eye, float), scene.material, scene.lights), 0, 1)
    return np.where(covered[..., None], img, 0.0), covered


def error_stats(actual, expected, mask):
    """RMSE and 99th-percentile absolute error over the pixels in ``mask``."""
    diff = np.abs(np.asarray(actual, float) - expected)[mask]
    if diff.size == 0:
        return {"rmse": 0.0, "p99": 0.0, "max": 0.0, "pixels": 0}
    return {
        "rmse": float(np.sqrt(np.mean(diff**2))),
        "p99": float(np.percentile(diff, 99)),
        "max": float(diff.max()),
        "pixels": int(mask.sum()),
    }


# The cache (README, "Tests"). A reference picture depends on nothing but its inputs' content and this
# file's code, so it is kept per process and, under pytest, on disk in the pytest cache
# (.pytest_cache/d/shadeview-reference): the two backends' runs of a test, and the next session, read it
# back instead of casting again. The key hashes every dataclass field of the scene, recursively (mesh
# arrays, materials, textures, lights, camera, render settings; a ``source`` field is a label, left
# out), the call's other arguments, this file's bytes and numpy's version. The reference imports nothing
# from shadeview, so a bug planted in shadeview/ or shaders/ reaches it only through the scene's content,
# which is in the key: the cache can only spare the work of a cast that would give the same result.

_SOURCE = Path(__file__).read_bytes() + _ALBEDO.read_bytes() + _SHEEN.read_bytes()  # the tables pbr reads
_MEMORY: OrderedDict[str, tuple] = OrderedDict()
MEMORY_BYTES = 256 * 2**20  # the process keeps the most recent results up to this size
DISK: Path | None = None  # set by tests/conftest.py to a folder of the pytest cache; None: memory only
STATS = {"memory": 0, "disk": 0, "computed": 0, "uncacheable": 0}


class Uncacheable(TypeError):
    """An input the key cannot describe: that call is computed, never cached."""


def _feed(h, obj) -> None:
    if obj is None or isinstance(obj, (bool, int, float, str, bytes, np.generic)):
        h.update(f"{type(obj).__name__}:{obj!r};".encode())
    elif isinstance(obj, np.ndarray):
        h.update(f"nd:{obj.dtype.str}:{obj.shape};".encode())
        h.update(np.ascontiguousarray(obj).tobytes())
    elif isinstance(obj, (tuple, list)):
        h.update(f"{type(obj).__name__}[{len(obj)}];".encode())
        for x in obj:
            _feed(h, x)
    elif isinstance(obj, dict):
        h.update(f"dict[{len(obj)}];".encode())
        for k in sorted(obj, key=repr):
            _feed(h, k)
            _feed(h, obj[k])
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        # Fields only: cached properties in __dict__ derive from them, and the reference reads fields alone.
        h.update(f"{type(obj).__module__}.{type(obj).__qualname__}{{".encode())
        for f in dataclasses.fields(obj):
            if f.name != "source":
                h.update(f.name.encode() + b"=")
                _feed(h, getattr(obj, f.name))
        h.update(b"}")
    else:
        raise Uncacheable(f"the reference cache cannot key a {type(obj).__qualname__}")


def cache_key(name: str, *args, **kwargs) -> str:
    h = hashlib.sha256(_SOURCE)
    h.update(f"{name};numpy {np.__version__};".encode())
    _feed(h, args)
    _feed(h, sorted(kwargs.items()))
    return h.hexdigest()


def _copy(result: tuple) -> tuple:
    return tuple(np.array(a, copy=True) for a in result)  # a test may write into what it gets


def _remember(key: str, result: tuple) -> None:
    _MEMORY[key] = result
    _MEMORY.move_to_end(key)
    while len(_MEMORY) > 1 and sum(a.nbytes for r in _MEMORY.values() for a in r) > MEMORY_BYTES:
        _MEMORY.popitem(last=False)


def _cached(fn, single=False):
    """``fn`` through the cache; ``single``: it returns one array, not a tuple of them."""
    out = (lambda r: r[0]) if single else (lambda r: r)  # noqa: E731

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            key = cache_key(fn.__name__, *args, **kwargs)
        except Uncacheable:
            STATS["uncacheable"] += 1
            return fn(*args, **kwargs)
        if key in _MEMORY:
            STATS["memory"] += 1
            _MEMORY.move_to_end(key)
            return out(_copy(_MEMORY[key]))
        path = None if DISK is None else DISK / f"{key}.npz"
        if path is not None and path.exists():
            try:
                with np.load(path) as z:
                    result = tuple(z[f"r{i}"] for i in range(len(z.files)))
                os.utime(path)  # recently used: kept by the pruning of old entries
                STATS["disk"] += 1
                _remember(key, result)
                return out(_copy(result))
            except (OSError, ValueError, KeyError, EOFError):
                pass  # a torn or foreign file: cast again and write it anew
        result = fn(*args, **kwargs)
        result = (np.asarray(result),) if single else tuple(np.asarray(a) for a in result)
        STATS["computed"] += 1
        _remember(key, result)
        if path is not None:
            try:  # written beside, then renamed: two workers writing one key each leave a whole file
                fd, tmp = tempfile.mkstemp(dir=DISK, suffix=".tmp")
                with os.fdopen(fd, "wb") as fh:
                    np.savez_compressed(fh, **{f"r{i}": a for i, a in enumerate(result)})  # a quarter of the size
                os.replace(tmp, path)
            except OSError:
                pass
        return out(_copy(result))

    wrapper.uncached = fn
    return wrapper


def use_disk(folder: Path, keep_days: float = 14) -> None:
    """Keep results in ``folder`` too; entries unused for ``keep_days`` are deleted."""
    global DISK
    DISK = Path(folder)
    DISK.mkdir(parents=True, exist_ok=True)
    old = time.time() - keep_days * 86400
    for p in DISK.iterdir():
        try:
            if p.stat().st_mtime < old or (p.suffix == ".tmp" and p.stat().st_mtime < time.time() - 3600):
                p.unlink()
        except OSError:
            pass


# The entry points the tests call; inside this file the casts call the uncached _raycast and _occluded,
# so a picture's own casts are not stored beside the picture. A call with a callable (occluded's ``hole``)
# cannot be keyed and is computed.
render_reference = _cached(render_reference)
render_supersampled = _cached(render_supersampled)
raycast = _cached(_raycast)
occluded = _cached(_occluded, single=True)
