"""Program variants: what a scene needs, as a frozen key, and its defines.

The key holds the light counts and feature bits, so absent light types, zero
attenuation terms and an all-zero ``ks`` compile to nothing (three.js's program
cache idea). ``uniforms.light_uniforms`` builds exactly the values a variant's
program uses; the program then checks that it has every one of them. Pure
numpy, no GL.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from shadeview.model import shading_models
from shadeview.model.materials import has_clearcoat, has_sheen, transmits
from shadeview.model.scene import LightsByType, Material, Object, Scene, lights_by_type
from shadeview.gpu.shadows import spot_faces
# Built in uniforms.py with every other uniform; still importable from here, where they were.
from shadeview.gpu.uniforms import alpha_uniforms, light_uniforms  # noqa: F401

# The unlit programs' entry files by stage (the lit ones are shading_models' rows): auxiliary
# buffers, facet indices (the buffers' transform with only the index out), line overlays, the
# viewer's text.
UNLIT_PROGRAMS = {
    "buffers": ("buffers.vert", "buffers.frag"),
    "face_id": ("buffers.vert", "face_id.frag"),
    "unlit": ("unlit.vert", "unlit.frag"),
    "hud": ("hud.vert", "hud.frag"),
    "shadow": ("shadow.vert", "shadow.frag"),
}
# A per-pixel model's other passes (a key's ``probe`` and ``shadow_mask``): the model's vertex stage, which
# hands on the point and the normal, and a fragment entry of their own.
PASS_FRAGMENTS = {"probe": "probe.frag", "shadow_mask": "shadow_mask.frag"}
# render.tone_map as output_frag.glsl's TONE_MAP define.
TONE_MAP_CODES = {"none": 0, "khronos_neutral": 1}

@dataclass(frozen=True)
class VariantKey:
    # A shading model's name (where the illumination is evaluated), or an unlit stage of UNLIT_PROGRAMS.
    stage: str
    num_dir: int = 0
    num_point: int = 0
    num_spot: int = 0
    ambient: bool = False
    specular: bool = False
    att_constant: bool = False  # some point/spot light has c != 1
    att_linear: bool = False
    att_quadratic: bool = False
    spot_smooth: bool = False  # some spot light has inner < cutoff
    spot_exponent: bool = False
    # Absent from the defines while off, so the programs of scenes without them are the same text as before:
    att_range: bool = False  # some point/spot light has a range window (glTF's)
    spot_gltf: bool = False  # some spot light has falloff "gltf" (per light: u_spot_gltf)
    exposure: bool = False  # render.exposure != 1 (u_exposure)
    tone_map: int = 0  # render.tone_map: 0 none, 1 khronos_neutral
    # The material's illumination model (materials.ILLUMINATIONS' index: 0 phong, 1 blinn, 2 pbr), 0 where
    # the choice changes nothing (blinn without a direct light, pbr with no light), so those share Phong's
    # program; its define is absent at 0, so a Phong program is the same text as before.
    illumination: int = 0
    clamp: bool = True
    srgb: bool = False
    flip_y: bool = True  # offscreen frames are drawn upside down so the readback needs no flip
    face_normals: bool = False  # buffers stage of flat shading: the facet's normal, not the vertex's
    nonfinite_flag: bool = False  # alpha 2 marks pixels whose unclamped intensity is NaN or Inf (tests)
    two_sided: bool = False  # back faces lit with the normal negated; off for closed meshes, which show none
    offset: bool = False  # several objects: positions move from their mesh's centre to the scene's (u_offset)
    vertex_color: bool = False  # the mesh has vertex colours: an a_color attribute
    decode_vertex_color: bool = False  # they are sRGB-coded and the scene manages colour: decoded per vertex
    texture: bool = False  # the object has a diffuse texture: a_uv and a sampler
    mirror_u: bool = False  # the texture wraps by mirrored repeat along u (folded in the shader)
    mirror_v: bool = False
    emission: bool = False  # the material emits: E is added to the lit sum (u_emission)
    normal_map: bool = False  # a model that evaluates per pixel reads the object's normal map (a_tangent, a sampler)
    emission_map: bool = False  # the emission is ke times the object's emission map (a_uv, a sampler)
    texture_uv2: bool = False  # the diffuse texture reads the mesh's second texture coordinates (a_uv2)
    emission_map_uv2: bool = False  # the emission map does
    # glTF's BRDF read per texel (material_maps_pars.glsl): the metallic-roughness picture, the occlusion
    # picture (under an ambient light), and whether each reads the second texture coordinates; absent from the
    # defines while off, so a program without them is the same text as before.
    mr_map: bool = False
    f0_color: bool = False  # pbr with KHR_materials_specular's factors: f0 a vec3 (brdf_pars.glsl's F0_COLOR)
    occlusion_map: bool = False
    mr_map_uv2: bool = False
    occlusion_map_uv2: bool = False
    # The material's alpha mode (alpha_frag.glsl); both off for an opaque one, which compiles as before.
    alpha_mask: bool = False  # discard where opacity < the cut-off (also in the buffers and facet indices)
    alpha_blend: bool = False  # blended over what is behind, the opacity as the dual-source second colour
    texture_alpha: bool = False  # opacity reads the diffuse texture's alpha channel
    # Thin glass (transmission_frag.glsl): the diffuse part times 1 − t, what is behind times t·c_diff·T through
    # the dual-source second colour; off (and its define absent) for every material without transmission.
    transmission: bool = False
    # Its pictures read per texel (material_maps_pars.glsl), only with transmission: the transmissionTexture
    # (t = transmission·R) and the thicknessTexture (T from thickness·G), and whether each reads a_uv2.
    transmission_map: bool = False
    thickness_map: bool = False
    transmission_map_uv2: bool = False
    thickness_map_uv2: bool = False
    # KHR_materials_sheen's layer (brdf_pars.glsl's SHEEN); off, its define absent, without a sheen colour.
    sheen: bool = False
    clearcoat: bool = False  # KHR_materials_clearcoat's layer (brdf_pars.glsl's CLEARCOAT), likewise
    instanced: bool = False  # the object is drawn once per instance: per-instance model and normal matrices
    # The pixel inspector's pass (probe.frag): the fragment writes what the pictures gave it instead of its
    # colour: C, E or the normal map's bent normal, as u_probe says (Renderer.sampled_inputs).
    probe: bool = False
    # The shadow-mask pass (shadow_mask.frag): the fragment writes what one light gives its point, lit, attached,
    # cast shadow or outside the cone, as u_mask_type and u_mask_index say (Renderer.render_frame(shadow=True)).
    shadow_mask: bool = False
    # Cast shadows (shadows_pars.glsl): bitmasks of the lights, by index within their type, whose visibility
    # is read from a shadow map, and the views of all of them; all 0 compiles no shadow code and no sampler.
    dir_shadows: int = 0
    point_shadows: int = 0
    spot_shadows: int = 0
    shadow_views: int = 0

    @property
    def lit(self) -> bool:
        return self.stage in shading_models.NAMES

    def defines(self) -> dict[str, int]:
        d = {"FLIP_Y": int(self.flip_y), "OBJECT_OFFSET": int(self.offset)}
        if self.instanced:  # absent otherwise, so an uninstanced program is the same text as before
            d["INSTANCED"] = 1
        if self.stage in ("buffers", "face_id", "shadow"):
            if self.stage != "shadow":
                d["FACE_NORMALS"] = int(self.face_normals)
            if self.alpha_mask and self.texture:  # the cut-out reads the texture: its coordinates and sampler
                d["HAS_TEXTURE"] = 1
            if self.texture_uv2:
                d["TEXTURE_UV2"] = 1
            if self.mirror_u or self.mirror_v:
                d.update(TEXTURE_MIRROR_U=int(self.mirror_u), TEXTURE_MIRROR_V=int(self.mirror_v))
        if self.lit:
            d.update(
                NUM_DIR_LIGHTS=self.num_dir,
                NUM_POINT_LIGHTS=self.num_point,
                NUM_SPOT_LIGHTS=self.num_spot,
                HAS_AMBIENT=int(self.ambient),
                HAS_SPECULAR=int(self.specular),
                ATT_CONSTANT=int(self.att_constant),
                ATT_LINEAR=int(self.att_linear),
                ATT_QUADRATIC=int(self.att_quadratic),
                SPOT_SMOOTH=int(self.spot_smooth),
                SPOT_EXPONENT=int(self.spot_exponent),
            )
            for name, on in (("ATT_RANGE", self.att_range), ("SPOT_GLTF", self.spot_gltf),
                             ("EXPOSURE", self.exposure), ("TONE_MAP", self.tone_map)):
                if on:
                    d[name] = int(on)
            if self.illumination:
                d["ILLUMINATION"] = self.illumination
            d.update(CLAMP_OUTPUT=int(self.clamp), SRGB_OUTPUT=int(self.srgb),
                     NONFINITE_FLAG=int(self.nonfinite_flag), TWO_SIDED=int(self.two_sided),
                     HAS_VERTEX_COLOR=int(self.vertex_color), HAS_TEXTURE=int(self.texture),
                     DECODE_VERTEX_COLOR=int(self.decode_vertex_color),
                     HAS_EMISSION=int(self.emission), HAS_NORMAL_MAP=int(self.normal_map),
                     HAS_EMISSION_MAP=int(self.emission_map))
            if self.texture_uv2 or self.emission_map_uv2:
                d.update(TEXTURE_UV2=int(self.texture_uv2), EMISSION_MAP_UV2=int(self.emission_map_uv2))
            for name, on in (("F0_COLOR", self.f0_color), ("HAS_MR_MAP", self.mr_map),
                             ("HAS_OCCLUSION_MAP", self.occlusion_map),
                             ("MR_MAP_UV2", self.mr_map_uv2), ("OCCLUSION_MAP_UV2", self.occlusion_map_uv2)):
                if on:
                    d[name] = 1
            if self.mirror_u or self.mirror_v:
                d.update(TEXTURE_MIRROR_U=int(self.mirror_u), TEXTURE_MIRROR_V=int(self.mirror_v))
            if self.shadow_views:  # absent otherwise, so a program without shadows is the same text as before
                d.update(DIR_SHADOWS=self.dir_shadows, POINT_SHADOWS=self.point_shadows,
                         SPOT_SHADOWS=self.spot_shadows, NUM_SHADOW_VIEWS=self.shadow_views)
        if self.transmission and self.lit:
            d["TRANSMISSION"] = 1
            for name, on in (("HAS_TRANSMISSION_MAP", self.transmission_map), ("HAS_THICKNESS_MAP", self.thickness_map),
                             ("TRANSMISSION_MAP_UV2", self.transmission_map_uv2),
                             ("THICKNESS_MAP_UV2", self.thickness_map_uv2)):
                if on:
                    d[name] = 1
        if self.sheen and self.lit:
            d["SHEEN"] = 1
        if self.clearcoat and self.lit:
            d["CLEARCOAT"] = 1
        if self.alpha_mask or self.alpha_blend:
            d.update(ALPHA_MASK=int(self.alpha_mask), ALPHA_BLEND=int(self.alpha_blend),
                     HAS_TEXTURE_ALPHA=int(self.texture_alpha))
        return d

    @property
    def files(self) -> tuple[str, str]:
        model = shading_models.model(self.stage)
        if model is None:
            return UNLIT_PROGRAMS[self.stage]
        for name, fragment in PASS_FRAGMENTS.items():
            if getattr(self, name):
                return (model.vertex, fragment)
        return model.files


def key_for(scene: Scene, stage: str, *, clamp: bool = True, flip_y: bool = True,
            face_normals: bool = False, nonfinite_flag: bool = False, obj: Object | None = None) -> VariantKey:
    """The variant that draws ``obj`` (the scene's only object when None) at ``stage``."""
    obj = obj if obj is not None else scene.objects[0]
    offset = len(scene.objects) > 1
    lights = scene.lights
    m = scene.material_of(obj)
    instanced = obj.instances is not None
    if shading_models.model(stage) is None:
        # The viewer's overlays (unlit, hud) draw one mesh: only the buffers and the shadow pass know several,
        # and instances.
        buffers = stage in ("buffers", "face_id")
        offset, instanced = offset and (buffers or stage == "shadow"), instanced and (buffers or stage == "shadow")
        # The buffers show the cut-out's holes, and light passes through them to what lies behind.
        if (buffers or stage == "shadow") and m.alpha_mode == "mask":
            alpha = texture_alpha(m, obj)
            return VariantKey(stage, flip_y=flip_y, face_normals=face_normals, offset=offset, alpha_mask=True,
                              texture=alpha, texture_alpha=alpha, texture_uv2=alpha and obj.texture.uv_set == 1,
                              mirror_u=alpha and obj.texture.wrap_u == "mirror",
                              mirror_v=alpha and obj.texture.wrap_v == "mirror", instanced=instanced)
        return VariantKey(stage, flip_y=flip_y, face_normals=face_normals, offset=offset, instanced=instanced)
    by = lights_by_type(lights)
    if m.unlit:
        # I = E + C·kd: the ambient term's program with kd for ka·ΣIa, and no light at all.
        by = LightsByType((), (), (), ())
        ambient = any(m.kd)
    else:
        ambient = any(any(l.intensity) for l in by.ambient) and any(m.ka)
        if m.illumination == "pbr":  # no ka; an ambient light of 0 is kept, so a slider's Ia = 0 compiles nothing
            ambient = bool(by.ambient)
    attenuated = by.point + by.spot
    spots = by.spot
    direct = len(by.direct)
    illumination = illumination_code(m, bool(direct), ambient)
    # glTF's pictures per texel under its BRDF, and under the classic mapping (phong, blinn) of its factors
    classic = m.illumination in ("phong", "blinn") and not m.unlit
    maps = obj.material_maps if illumination == 2 or classic else None
    mr = maps.metallic_roughness if maps is not None else None
    occlusion = maps.occlusion if maps is not None and ambient else None
    glass = illumination == 2 and transmits(m) and m.alpha_mode != "mask"
    # thin glass's pictures; a thickness only tints at a finite attenuation distance
    through = maps.transmission if maps is not None and glass else None
    thick = maps.thickness if maps is not None and glass and m.attenuation_distance > 0 and m.thickness > 0 else None
    masks = [sum(1 << i for i, light in enumerate(kind) if light.shadows) for kind in (by.directional, by.point, by.spot)]
    views = (bin(masks[0]).count("1") + 6 * bin(masks[1]).count("1")
             + sum(spot_faces(light) for light in spots if light.shadows))
    return VariantKey(
        stage=stage,
        num_dir=len(by.directional),
        num_point=len(by.point),
        num_spot=len(spots),
        ambient=ambient,
        # glTF's BRDF has no ks: its specular bit is widened's, bool(direct), so the live key is the same
        specular=bool((any(m.ks) or illumination == 2) and direct),
        illumination=illumination,
        att_constant=any(l.attenuation[0] != 1.0 for l in attenuated),
        att_linear=any(l.attenuation[1] != 0.0 for l in attenuated),
        att_quadratic=any(l.attenuation[2] != 0.0 for l in attenuated),
        # A gltf falloff reads cos inner whatever the angles (an inner equal to the cutoff is a 0.001-wide edge).
        spot_smooth=any(l.inner_deg < l.cutoff or l.falloff == "gltf" for l in spots),
        spot_exponent=any(l.exponent != 0.0 for l in spots),
        att_range=any(l.range is not None for l in attenuated),
        spot_gltf=any(l.falloff == "gltf" for l in spots),
        exposure=clamp and scene.render.exposure != 1.0,  # unclamped output is the model's own value
        tone_map=TONE_MAP_CODES[scene.render.tone_map] if clamp else 0,
        clamp=clamp,
        srgb=scene.srgb,
        flip_y=flip_y,
        nonfinite_flag=nonfinite_flag,
        two_sided=lit_from_behind(scene, m) and shows_back_faces(scene, obj),
        offset=offset,
        vertex_color=obj.mesh.colors is not None,
        decode_vertex_color=obj.mesh.colors is not None and scene.srgb and obj.mesh.color_space == "srgb",
        texture=obj.texture is not None,
        mirror_u=obj.texture is not None and obj.texture.wrap_u == "mirror",
        mirror_v=obj.texture is not None and obj.texture.wrap_v == "mirror",
        emission=any(m.ke),
        normal_map=obj.normal_map is not None and shading_models.model(stage).normal_map,
        emission_map=obj.emission_map is not None and any(m.ke),
        texture_uv2=obj.texture is not None and obj.texture.uv_set == 1,
        emission_map_uv2=obj.emission_map is not None and any(m.ke) and obj.emission_map.uv_set == 1,
        mr_map=mr is not None,
        f0_color=illumination == 2 and (m.specular != 1.0 or tuple(m.specular_color) != (1.0, 1.0, 1.0)),
        occlusion_map=occlusion is not None,
        mr_map_uv2=mr is not None and mr.uv_set == 1,
        occlusion_map_uv2=occlusion is not None and occlusion.uv_set == 1,
        alpha_mask=m.alpha_mode == "mask",
        alpha_blend=m.alpha_mode == "blend",
        texture_alpha=texture_alpha(m, obj),
        # a cut-out's glass stays its cut-out, opaque (the reference's one layer an object has no holes)
        transmission=glass,
        transmission_map=through is not None,
        thickness_map=thick is not None,
        transmission_map_uv2=through is not None and through.uv_set == 1,
        thickness_map_uv2=thick is not None and thick.uv_set == 1,
        sheen=illumination == 2 and has_sheen(m),
        clearcoat=illumination == 2 and has_clearcoat(m),
        instanced=instanced,
        dir_shadows=masks[0],
        point_shadows=masks[1],
        spot_shadows=masks[2],
        shadow_views=views,
    )


def widened(key):
    """``key`` with every feature bit that only a uniform's value turns on: ambient, specular, the three
    attenuation terms, the spot's smooth edge and exponent, wherever its lights can use them. The live front
    ends (the viewer, ``serve``) draw with these, so that a slider taking ks, Ia or an attenuation term to or
    from zero changes a uniform, not the program. At the values that turn a bit off (ks = 0, Ia = 0,
    c, l, q = 1, 0, 0, inner = cutoff, exponent 0) each widened term adds or multiplies by an exact 0 or 1, so
    the picture is the narrow key's, byte for byte (tests/test_live_set.py). A technique's own key, or an unlit
    stage's, is returned as it is."""
    if not isinstance(key, VariantKey) or not key.lit:
        return key
    direct = key.num_dir + key.num_point + key.num_spot
    attenuated = bool(key.num_point + key.num_spot)
    spots = bool(key.num_spot)
    return dataclasses.replace(key, ambient=True, specular=bool(direct), att_constant=attenuated,
                               att_linear=attenuated, att_quadratic=attenuated, spot_smooth=spots,
                               spot_exponent=spots)


def illumination_code(material: Material, direct: bool, ambient: bool) -> int:
    """The key's ILLUMINATION for ``material``: 1 for blinn under a direct light (with ks = 0 too, so that a
    live slider raising ks keeps Blinn's program), 2 for pbr lit by something, else 0 (Phong's program: an
    unlit material, or nothing the choice would change)."""
    if material.unlit:
        return 0
    if material.illumination == "blinn":
        return int(direct)
    if material.illumination == "pbr":
        return 2 if direct or ambient else 0
    return 0


def texture_alpha(material: Material, obj: Object) -> bool:
    """Whether the object's opacity reads its texture's alpha: a mask or blend material on a picture with one."""
    return material.alpha_mode != "opaque" and obj.texture is not None and obj.texture.alpha is not None


def blends(material: Material) -> bool:
    """A blended material: drawn after the opaque objects, back to front, without depth writes."""
    return material.alpha_mode == "blend"


def lit_from_behind(scene: Scene, material: Material) -> bool:
    """Whether a back face of the material is lit (with its normal negated) rather than culled or left dark:
    the material's own ``double_sided`` where it says, else the scene's ``render.two_sided``."""
    return scene.render.two_sided if material.double_sided is None else material.double_sided


def culls_back_faces(material: Material) -> bool:
    """A single-sided material (glTF ``doubleSided: false``): its back faces are not drawn at all."""
    return material.double_sided is False


def shows_back_faces(scene: Scene, obj) -> bool:
    """Whether a back face of ``obj`` (an Object, or a bare Mesh) can be seen: always for an open mesh;
    for a closed, consistently wound one (inside-out files are re-wound when they load) only when the
    eye, or the near plane, reaches inside its bounding sphere, or any instance's (a mirroring
    instance reverses its winding, and the renderer its front face with it)."""
    cam = scene.camera
    mesh = obj.mesh if isinstance(obj, Object) else obj
    if not mesh.is_closed:
        return True
    if not isinstance(obj, Object) or obj.instances is None:
        reach = float(np.linalg.norm(np.subtract(cam.eye, mesh.center))) - (cam.near or 0.0)
        return reach <= mesh.radius
    centers, radii = obj.spheres
    reach = np.sqrt(((np.asarray(cam.eye) - centers) ** 2).sum(axis=1)) - (cam.near or 0.0)
    return bool((reach <= radii).any())
