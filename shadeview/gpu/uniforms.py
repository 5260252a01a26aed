"""Every uniform a program gets, built here and nowhere else: the transform, an object's offset, the lighting,
the alpha mode, the shadow maps, the pictures on their texture units and the extra passes' own values.

Values are float64 on the host, positions relative to the frame's origin (the scene's centre), until the
program writes them (``Program.write``: float32 or int32). No GL import: what binds a picture is handed in.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from shadeview.core import brdf_albedo, sheen_albedo
from shadeview.geometry.vectors import unit as _unit
from shadeview.model.materials import dielectric_f0, specular_f0, volume_tint
from shadeview.model.scene import Material, Scene, lights_by_type

# The texture unit of each sampler a program may have, one unit per picture, so that the pictures of a group
# stay bound while its objects draw.
TEXTURE_UNIT, NORMAL_MAP_UNIT, EMISSION_MAP_UNIT, SHADOW_MAP_UNIT = 0, 1, 2, 3
BRDF_ALBEDO_UNIT = 4  # glTF's BRDF's directional albedo (core/brdf_albedo.py), the same for every object
MR_MAP_UNIT, OCCLUSION_MAP_UNIT = 5, 6  # glTF's metallic-roughness and occlusion pictures (MaterialMaps)
TRANSMISSION_MAP_UNIT, THICKNESS_MAP_UNIT = 7, 8  # thin glass's (MaterialMaps.transmission, .thickness)
# The names a caller asks a compiled program about: one that lacks them had them compiled out.
OFFSET, SHADOW_MAP = "u_offset", "u_shadow_map"


def transform(mvp: np.ndarray) -> dict[str, np.ndarray]:
    """The vertex transform: GLSL's matrices are column-major, numpy's arrays row-major."""
    return {"u_mvp": mvp.T}


def offset(center: np.ndarray, origin: np.ndarray) -> dict[str, np.ndarray]:
    """An object's positions are relative to its centre, the frame's to ``origin``."""
    return {OFFSET: center - origin}


def alpha_uniforms(key, material: Material) -> dict[str, np.ndarray]:
    """The alpha mode's uniforms of ``key``'s program: the material's alpha, and the cut-off of a mask."""
    u = {}
    if key.alpha_mask or key.alpha_blend:
        u["u_alpha"] = np.array(float(material.alpha))
    if key.alpha_mask:
        u["u_alpha_cutoff"] = np.array(float(material.alpha_cutoff))
    return u


def light_uniforms(key, scene: Scene, origin: np.ndarray, eye: np.ndarray,
                   material: Material | None = None) -> dict[str, np.ndarray]:
    """Values of every lighting uniform of ``key``'s program, positions relative to ``origin``,
    for ``material`` (the scene's when None)."""
    if not key.lit:
        return {}
    m = material if material is not None else scene.material
    u: dict[str, np.ndarray] = alpha_uniforms(key, m)
    if key.emission:
        u["u_emission"] = np.array(m.ke)
    if getattr(key, "exposure", False):
        u["u_exposure"] = np.array(float(scene.render.exposure))
    if m.unlit:
        if key.ambient:
            u["u_ambient"] = np.array(m.kd)
        return u
    if getattr(key, "illumination", 0) == 2:
        u.update(pbr_uniforms(m))
        if getattr(key, "f0_color", False):  # KHR_materials_specular: a dielectric's f0 per channel
            u["u_f0"] = specular_f0(m)
        if getattr(key, "transmission", False):
            u["u_transmission"] = np.array(float(m.transmission))
            if getattr(key, "thickness_map", False):  # T per texel (transmission_frag.glsl)
                u["u_attenuation_color"] = np.array(m.attenuation_color, dtype=np.float64)
                u["u_thickness"] = np.array(float(m.thickness) / float(m.attenuation_distance))
            else:
                u["u_volume_tint"] = np.array(volume_tint(m), dtype=np.float64)
        u["u_eye"] = eye - origin
        if key.ambient:  # glTF's BRDF has no ka: the table's albedo takes its place (brdf_pars.glsl)
            u["u_ambient"] = np.sum([l.intensity for l in lights_by_type(scene.lights).ambient], axis=0) * np.ones(3)
            if not getattr(key, "mr_map", False):  # a per-texel roughness reads the whole table (brdf_pars.glsl)
                u["u_brdf_row"] = brdf_row(float(m.roughness))
        if not key.num_dir + key.num_point + key.num_spot and not getattr(key, "mr_map", False):
            del u["u_roughness"]  # the row holds the roughness: no light reads it
        if getattr(key, "sheen", False):  # KHR_materials_sheen's layer (brdf_pars.glsl's SHEEN)
            u.update(sheen_uniforms(m, bool(key.num_dir + key.num_point + key.num_spot)))
        if getattr(key, "clearcoat", False):  # KHR_materials_clearcoat's layer (brdf_pars.glsl's CLEARCOAT)
            u["u_clearcoat"] = np.array(float(m.clearcoat))
            if key.num_dir + key.num_point + key.num_spot:
                u["u_clearcoat_roughness"] = np.array(float(m.clearcoat_roughness))
            if key.ambient:  # the coat lobe's directional albedo A + B (F = 1) at its roughness
                row = brdf_row(float(m.clearcoat_roughness))
                u["u_coat_row"] = row[:, 0] + row[:, 1]
    elif key.num_dir + key.num_point + key.num_spot:
        u["u_kd"] = np.array(m.kd)
    if key.ambient and getattr(key, "illumination", 0) != 2:
        total = np.sum([l.intensity for l in lights_by_type(scene.lights).ambient], axis=0)
        u["u_ambient"] = np.array(m.ka) * total
    if key.specular and getattr(key, "illumination", 0) != 2:
        u["u_eye"] = eye - origin
        u["u_ks"] = np.array(m.ks)
        u["u_shininess"] = np.array(m.shininess)
    if getattr(key, "mr_map", False) and getattr(key, "illumination", 0) != 2 and key.num_dir + key.num_point + \
            key.num_spot:
        # the classic mapping per texel (brdf_pars.glsl's classic_set_texel): kd and ks from b and m, n from
        # r, in place of the material's own
        for name in ("u_kd", "u_ks", "u_shininess"):
            u.pop(name, None)
        u.update({k: v for k, v in pbr_uniforms(m).items() if k in ("u_base_color", "u_metallic")
                  or (k == "u_roughness" and key.specular)})
    att = key.att_constant or key.att_linear or key.att_quadratic
    _, dirs, points, spots = lights_by_type(scene.lights)
    if dirs:
        # The shader wants L, the way to the light: minus the travel direction.
        u["u_dir_L"] = np.array([-_unit(l.direction) for l in dirs])
        u["u_dir_I"] = np.array([l.intensity for l in dirs])
    if points:
        u["u_point_pos"] = np.array([l.position for l in points]) - origin
        u["u_point_I"] = np.array([l.intensity for l in points])
        if att:
            u["u_point_att"] = np.array([l.attenuation for l in points])
        if getattr(key, "att_range", False):  # 0: this light has no window
            u["u_point_range"] = np.array([l.range or 0.0 for l in points])
    if spots:
        u["u_spot_pos"] = np.array([l.position for l in spots]) - origin
        u["u_spot_dir"] = np.array([_unit(l.direction) for l in spots])
        u["u_spot_I"] = np.array([l.intensity for l in spots])
        u["u_spot_cos_cutoff"] = np.array([math.cos(math.radians(l.cutoff)) for l in spots])
        if key.spot_smooth:
            u["u_spot_cos_inner"] = np.array([math.cos(math.radians(l.inner_deg)) for l in spots])
        if key.spot_exponent:
            u["u_spot_exponent"] = np.array([l.exponent for l in spots])
        if att:
            u["u_spot_att"] = np.array([l.attenuation for l in spots])
        if getattr(key, "att_range", False):
            u["u_spot_range"] = np.array([l.range or 0.0 for l in spots])
        if getattr(key, "spot_gltf", False):
            u["u_spot_gltf"] = np.array([float(l.falloff == "gltf") for l in spots])
    return u


def pbr_uniforms(m: Material) -> dict[str, np.ndarray]:
    """glTF's BRDF's material (brdf_pars.glsl): its base colour, metallic, roughness and a dielectric's f0."""
    return {"u_base_color": np.array(m.base_color, dtype=np.float64), "u_metallic": np.array(float(m.metallic)),
            "u_roughness": np.array(float(m.roughness)), "u_f0": np.array(dielectric_f0(float(m.ior)))}


def sheen_uniforms(m: Material, direct: bool) -> dict[str, np.ndarray]:
    """The sheen's colour and its albedo's row at the material's sheen roughness (E at the N·V nodes,
    interpolated along roughness on the host as brdf_row is); the roughness itself only a light reads."""
    u = {"u_sheen_color": np.array(m.sheen_color, dtype=np.float64),
         "u_sheen_row": sheen_albedo.row(float(m.sheen_roughness))}
    if direct:
        u["u_sheen_roughness"] = np.array(float(m.sheen_roughness))
    return u


@functools.lru_cache(maxsize=64)
def brdf_row(roughness: float) -> np.ndarray:
    """The albedo table's row at ``roughness`` (brdf_pars.glsl's u_brdf_row): (A, B, E_d) at the N·V nodes,
    interpolated along roughness as the shader's four-texel read would, so that a fragment reads two."""
    tab = brdf_albedo.table()
    n = tab.shape[1]
    y = min(max(roughness, 0.0), 1.0) * (n - 1)
    j = min(int(math.floor(y)), n - 2)
    f = y - j
    row = tab[:, j] * (1.0 - f) + tab[:, j + 1] * f
    row.flags.writeable = False  # shared by every call: the cache hands out the one array
    return row


def shadow_uniforms(key, views: list, first: dict[str, list[int]], tiles: list[tuple]) -> dict[str, np.ndarray]:
    """The shadow uniforms of a lit program (``key`` with shadows), its sampler apart."""
    u = {
        "u_shadow_mvp": np.array([v.mvp.T for v in views]),
        "u_shadow_plane": np.array([v.plane for v in views]),
        "u_shadow_tile": np.array([t for t in tiles], dtype=np.float64),
        # per texel of the tile: the texel's width is (texel[0] + texel[1] · depth) / tile size
        "u_shadow_texel": np.array([(v.texel[0] / t[2], v.texel[1] / t[2]) for v, t in zip(views, tiles)]),
    }
    if key.dir_shadows:
        u["u_dir_shadow_view"] = np.array(first["dir"])
    if key.point_shadows:
        u["u_point_shadow_view"] = np.array(first["point"])
    if key.spot_shadows:
        u["u_spot_shadow_view"] = np.array(first["spot"])
        u["u_spot_shadow_faces"] = np.array([6 if v >= 0 and views[v].cube else 1 for v in first["spot"]])
    return u


def bind_shadow_map(prog, atlas, key, shared: dict) -> None:
    """The kept atlas on its unit and its views' uniforms into ``shared``, for a program that reads it."""
    atlas.texture.use(SHADOW_MAP_UNIT)
    prog.set_sampler(SHADOW_MAP, SHADOW_MAP_UNIT)
    shared.update(shadow_uniforms(key, atlas.views, atlas.first, atlas.tiles))


def bind_pictures(prog, textures, scene: Scene, shared: dict, texture, alpha: bool, normal_map=None,
                  normal_scale: float = 1.0, emission_map=None, material_maps=None) -> None:
    """An object's pictures on their units, for the samplers ``prog`` has (the normal map's scale into
    ``shared``); ``textures`` uploads them (``GpuResources.texture``). A picture the compiler dropped (the
    surface colour multiplies 0: no light, an unlit kd of 0) has no sampler to bind: binding it anyway was a
    ShaderError."""
    if texture is not None and "u_texture" in prog.uniforms:
        textures.texture(texture, scene.srgb, alpha=alpha).use(TEXTURE_UNIT)
        prog.set_sampler("u_texture", TEXTURE_UNIT)
    if normal_map is not None and "u_normal_map" in prog.uniforms:
        textures.texture(normal_map, srgb=False).use(NORMAL_MAP_UNIT)
        prog.set_sampler("u_normal_map", NORMAL_MAP_UNIT)
        shared["u_normal_scale"] = np.array(float(normal_scale))
    if emission_map is not None and "u_emission_map" in prog.uniforms:
        textures.texture(emission_map, scene.srgb).use(EMISSION_MAP_UNIT)
        prog.set_sampler("u_emission_map", EMISSION_MAP_UNIT)
    if material_maps is not None:  # data, as stored: never sRGB-decoded (material_maps_pars.glsl)
        for field, name, unit in (("metallic_roughness", "u_mr_map", MR_MAP_UNIT),
                                  ("occlusion", "u_occlusion_map", OCCLUSION_MAP_UNIT),
                                  ("transmission", "u_transmission_map", TRANSMISSION_MAP_UNIT),
                                  ("thickness", "u_thickness_map", THICKNESS_MAP_UNIT)):
            picture = getattr(material_maps, field)
            if picture is not None and name in prog.uniforms:
                textures.texture(picture, srgb=False).use(unit)
                prog.set_sampler(name, unit)
        if material_maps.occlusion is not None and "u_occlusion_map" in prog.uniforms:
            shared["u_occlusion_strength"] = np.array(float(material_maps.occlusion_strength))
    if "u_brdf_albedo" in prog.uniforms:
        textures.brdf_albedo().use(BRDF_ALBEDO_UNIT)
        prog.set_sampler("u_brdf_albedo", BRDF_ALBEDO_UNIT)


def shadow_view(view, key, material: Material) -> dict[str, np.ndarray]:
    """The shadow pass's: one light's view, the depth plane its linear depth is measured from, a cut-out's alpha."""
    return {**transform(view.mvp), "u_depth_plane": view.plane, **alpha_uniforms(key, material)}


def view_depth(view) -> dict[str, np.ndarray]:
    """The buffers pass's eye-space depth: the view matrix's third row."""
    return {"u_view_z": view.view[2]}


def face_base(first_face: int) -> dict[str, np.ndarray]:
    """The facets are numbered across the objects, in their order (a float: the target is R32F)."""
    return {"u_face_base": np.array(float(first_face))}


def shadow_mask(type_code: int, nth: int) -> dict[str, np.ndarray]:
    """The shadow-mask pass's int uniforms: which light's code the fragment writes (phong.frag's SHADOW_MASK)."""
    return {"u_mask_type": np.array(type_code), "u_mask_index": np.array(nth)}


def probe(which: int) -> dict[str, np.ndarray]:
    """The inspector's pass: 0 the surface colour C, 1 the emission E, 2 the normal map's bent normal."""
    return {"u_probe": np.array(which)}


def line(mvp: np.ndarray, color) -> dict[str, np.ndarray]:
    """An overlay's lines: their transform and their one colour."""
    return {**transform(mvp), "u_color": np.asarray(color, dtype=np.float64)}
