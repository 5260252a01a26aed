"""glTF's extensions: every Khronos and EXT extension the loader knows, what it does with each, and the check
of a file's extensions against them. No GL, no trimesh.
"""

from __future__ import annotations

from shadeview.core.errors import MeshError, warn

# Every Khronos and EXT extension the loader knows: (status, what it is, what happens). "implemented":
# read. "ignored": the file renders without it, with one warning naming it (and, where the file requires
# it, saying so and what is drawn instead). "undecodable": data only a decoder reads; a file
# that merely uses it carries a fallback, which is read. The README's extension table is this one.
EXTENSIONS = {
    "KHR_mesh_quantization": ("implemented", "quantized vertex attributes", "integer attributes read, normalized or not"),
    "KHR_texture_transform": ("implemented", "texture transforms",
                              "the base colour texture's offset, rotation, scale and texCoord applied to its UVs"),
    "KHR_materials_emissive_strength": ("implemented", "emission above 1", "multiplies emissiveFactor into ke"),
    "KHR_materials_unlit": ("implemented", "unlit materials", "unlit = true"),
    "EXT_mesh_gpu_instancing": ("implemented", "instanced nodes",
                                "one object drawn instanced: one upload, one draw call"),
    "KHR_materials_pbrSpecularGlossiness": ("implemented", "specular-glossiness materials",
                                            "under illumination pbr converted to metallic-roughness per texel "
                                            "(the exporters' and Babylon.js's conversion; diffuseTexture and "
                                            "specularGlossinessTexture give a base colour and a metallic-roughness "
                                            "picture), approximately: the round trip metal-rough → spec-gloss → "
                                            "metal-rough is exact for plain metals and dielectrics, elsewhere f0 up "
                                            "to 0.06 off (a dark metal comes back a black dielectric); under phong "
                                            "diffuse as kd with its picture, specular as ks, 1 − glossiness as the "
                                            "roughness"),
    "KHR_materials_clearcoat": ("implemented", "a clear coat",
                                "a coat under illumination pbr: a GGX lobe of f0 0.04 over the base, mixed in by "
                                "clearcoat × Schlick at N·V; the two pictures' means folded into the factors, the "
                                "coat's normal map not read, the emission not darkened; none under phong"),
    "KHR_materials_sheen": ("implemented", "sheen",
                            "a sheen layer under illumination pbr: the Charlie lobe over the base, which the "
                            "spec's albedo scaling dims; the two pictures' means folded into the factors; "
                            "none under phong"),
    "KHR_materials_transmission": ("implemented", "transmission",
                                   "thin glass under illumination pbr, approximately: the diffuse part × (1 − t) "
                                   "over what is behind × t·c_diff, the specular kept, t = transmissionFactor × the "
                                   "transmissionTexture's R read per texel where the shading model evaluates; no "
                                   "refraction and no rough transmission (behind is seen unbent and sharp); opaque "
                                   "under phong"),
    "KHR_materials_volume": ("implemented", "volumes",
                             "what glass lets through tinted by attenuationColor^(thickness/attenuationDistance) "
                             "(Beer–Lambert), thickness = thicknessFactor × the thicknessTexture's G read per texel "
                             "where the shading model evaluates; no refraction (the thickness tints, it bends "
                             "nothing)"),
    "KHR_materials_ior": ("implemented", "an index of refraction",
                          "f0 = ((ior − 1)/(ior + 1))² under illumination pbr; the 0.04 of ior 1.5 under phong"),
    "KHR_materials_specular": ("implemented", "a specular colour and strength",
                               "specularFactor and specularColorFactor scale a dielectric's f0 under illumination "
                               "pbr (f90 stays 1; their pictures are not read); ks from metallic-roughness under phong"),
    "KHR_materials_iridescence": ("ignored", "iridescence", "none"),
    "KHR_materials_anisotropy": ("ignored", "anisotropic highlights", "an isotropic lobe"),
    "KHR_materials_dispersion": ("ignored", "dispersion", "none"),
    "KHR_materials_diffuse_transmission": ("ignored", "diffuse transmission", "opaque"),
    "KHR_materials_variants": ("ignored", "material variants", "each primitive's default material"),
    "KHR_lights_punctual": ("implemented", "the file's lights",
                            "the scene's lights (with the default ambient) unless a scene file sets lights; "
                            "directional in lux, point and spot in candela with their range window and cone"),
    "EXT_lights_image_based": ("ignored", "image-based lights", "the scene's lights"),
    "KHR_animation_pointer": ("ignored", "animated properties", "the still scene"),
    "KHR_xmp_json_ld": ("ignored", "XMP metadata", "not read"),
    "KHR_texture_basisu": ("undecodable", "Basis Universal textures", "the texture's fallback source, if any"),
    "EXT_texture_webp": ("implemented", "WebP textures", "the WebP picture, else the texture's fallback source"),
    "EXT_texture_avif": ("undecodable", "AVIF textures", "the texture's fallback source, if any"),
    "KHR_draco_mesh_compression": ("implemented", "Draco-compressed geometry",
                                   "decoded with DracoPy (pip install shadeview[draco]); without it, the uncompressed "
                                   "fallback accessors, or refused in one line naming the extra"),
    "EXT_meshopt_compression": ("implemented", "meshopt-compressed buffers",
                                "decoded with the meshoptimizer package (pip install shadeview[meshopt]), its "
                                "filters too; without it, the uncompressed fallback buffers, or refused naming the extra"),
    "KHR_meshopt_compression": ("undecodable", "meshopt-compressed buffers", "the uncompressed fallback buffers"),
}


def check_extensions(doc: dict, path: str) -> None:
    """Refuse a file that requires an extension the loader cannot decode or does not know; warn once of those
    it requires or uses and ignores. A required "ignored" one adds to a complete glTF material or scene (a
    iridescence, ...), so the file is drawn without it, as three.js does, and the warning
    says the file asked for it and what is drawn instead: a refusal would show nothing at all."""
    required = doc.get("extensionsRequired") or []
    used = doc.get("extensionsUsed") or []
    if not isinstance(required, list) or not isinstance(used, list):
        raise MeshError(f"{path}: extensionsRequired and extensionsUsed must be lists of names")
    for ext in required:
        status, what, _ = EXTENSIONS.get(ext, ("unknown", "an extension the loader does not know", ""))
        if status == "undecodable":
            raise MeshError(f"{path}: needs {ext} ({what}), which the loader cannot decode")
        if status == "unknown":
            raise MeshError(f"{path}: needs {ext} ({what}), which the loader does not implement")
    asked = sorted({str(e) for e in required if EXTENSIONS[e][0] == "ignored"})
    if asked:
        instead = "; ".join(f"{e}: {EXTENSIONS[e][2]}" for e in asked)
        warn(f"{path}: requires {', '.join(asked)}, which the loader does not implement; drawn without "
             f"({instead})")
    ignored = sorted({str(e) for e in used if EXTENSIONS.get(e, ("unknown",))[0] != "implemented"} - set(asked))
    if ignored:
        warn(f"{path}: renders without the glTF extensions {', '.join(ignored)} (see the README's extension table)")
