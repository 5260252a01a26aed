"""The mutation check: plant each known bug, one at a time, and prove the suite fails.

    python tests/mutation.py              # every mutant; exit 1 if any survives
    python tests/mutation.py --table      # also print the table of docs/internals.md ("The mutation check")
    python tests/mutation.py blinn        # only the mutants whose name contains "blinn"
    python tests/mutation.py --changed    # only those whose files differ from main (committed or not)
    python tests/mutation.py --check      # only check that every edit applies, exactly once; no tests run

Each mutant is one or more exact text edits of a file of ``shaders/`` or
``shadeview/``, applied to a fresh copy of the package in a temporary folder
(the working tree is never touched). The repository's own tests then run
against that copy (``PYTHONPATH``, checked by conftest), on EGL alone, stopping
at the first failure. An edit whose text is not found exactly once is an error
of this script, so a mutant cannot rot into a no-op when the code changes.
First the same tests must pass on an unmutated copy: otherwise every mutant
would be "caught" by a broken suite.

``--changed`` picks the mutants whose ``path``, ``also`` or test files differ from
the merge-base of HEAD with ``main`` (``origin/main`` where there is no local
``main``), uncommitted and untracked changes included: the edit-test loop's
check. The runs read the CPU reference's pictures from the pytest cache
(.pytest_cache; keyed by content, so a mutant cannot be hidden by it: see
tests/reference.py), and each runs its tests on one core, two mutants at a time.

Its own step of .ci/run, after the README's test command, with every mutant;
about 9 minutes on two cores shared with other work (124 mutants).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

MATERIAL_TERMS = "tests/test_material_terms.py"
NORMAL_MAPS = "tests/test_normal_maps.py"
ALPHA = "tests/test_alpha.py"
SOAK = "tests/test_soak.py::test_nothing_grows_while_serve_is_kept_busy"
REFERENCE = ["tests/test_shading_reference.py", "tests/test_stress_numeric.py", "tests/test_gltf_nodes.py"]
ILLUM = "tests/test_illumination.py"  # the illumination models' mutants (issue 30, item 1)
GLASS = "tests/test_glass.py"  # thin glass's mutants (issue 30, item 4)
SPECGLOSS = "tests/test_gltf_specgloss.py"  # specular-glossiness converted for pbr
GLASS_PICTURES = "tests/test_glass_pictures.py"  # its thickness and transmission pictures per texel
LAYERS = "tests/test_material_layers.py"  # the material layers' mutants (sheen, clear coat)


@dataclass(frozen=True)
class Mutant:
    name: str
    path: str  # relative to the repository: shaders/… or shadeview/…
    edits: tuple[tuple[str, str], ...]  # (exact old text, new text), each old text present exactly once
    tests: tuple[str, ...] = tuple(REFERENCE)
    also: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = ()  # edits of further files

# flat.* and gouraud.* differ in this one line, in both stages, so these mutants edit both files.
NOPERSPECTIVE = ("#define LIT_INTERPOLATION smooth", "#define LIT_INTERPOLATION noperspective")
FLAT_SMOOTHED = ("#define LIT_INTERPOLATION flat", "#define LIT_INTERPOLATION smooth")
GLTF_READER = ("tests/test_gltf_reader.py",)
GLTF_MATERIALS = ("tests/test_gltf_materials.py",)
TEXEL = "tests/test_material_maps.py"
INPUT_GUARDS, SERVE_GUARDS = "tests/test_input_guards.py", "tests/test_serve_guards.py"
BATCH_BOUNDS = "tests/test_batch_bounds.py"
INSTANCING = ("tests/test_instancing.py",)
EXPLAIN = ("tests/test_explain.py",)
EXPLAIN_INPUTS = ("tests/test_explain_inputs.py",)
OVERRIDES = ("tests/test_overrides.py",)
SLIDE_LIST = ("tests/test_slides.py::test_every_file_is_listed_and_every_listed_slide_has_a_file",)
TERMS = ("tests/test_terms.py",)
SHADOWS = ("tests/test_shadows.py",)
MSAA = "tests/test_msaa.py"
DIAGRAM = ("tests/test_inspector_diagram.py",)
GLTF_LIGHTS = ("tests/test_gltf_lights.py",)


MUTANTS = (
    Mutant("attenuation divide not floored (NaN on the light's foot)", "shaders/illumination_pars.glsl",
           (("return 1.0 / max(denom, 1e-30);", "return 1.0 / denom;"),)),
    Mutant("directional intensities indexed in reverse", "shaders/illumination_pars.glsl",
           (("direct_light(N, u_dir_L[i], V, u_dir_I[i], 1.0, D, S);",
             "direct_light(N, u_dir_L[i], V, u_dir_I[NUM_DIR_LIGHTS - 1 - i], 1.0, D, S);"),)),
    Mutant("spot axes indexed in reverse", "shaders/illumination_pars.glsl",
           (("float cos_g = dot(-L, u_spot_dir[i]);", "float cos_g = dot(-L, u_spot_dir[NUM_SPOT_LIGHTS - 1 - i]);"),)),
    Mutant("point positions indexed in reverse", "shaders/illumination_pars.glsl",
           (("vec3 L = towards(u_point_pos[i], P, d);",
             "vec3 L = towards(u_point_pos[NUM_POINT_LIGHTS - 1 - i], P, d);"),)),
    Mutant("specular kept where N·L <= 0", "shaders/illumination_pars.glsl",
           (("    if (ndotl <= 0.0) return vec3(0.0);\n    vec3 I = kd * Ip * ndotl;",
             "    vec3 I = kd * Ip * max(ndotl, 0.0);"),)),
    Mutant("Gouraud interpolated without perspective", "shaders/gouraud.vert", (NOPERSPECTIVE,),
           also=(("shaders/gouraud.frag", (NOPERSPECTIVE,)),)),
    Mutant("flat's facet values interpolated like Gouraud's", "shaders/flat.vert", (FLAT_SMOOTHED,),
           also=(("shaders/flat.frag", (FLAT_SMOOTHED,)),)),
    Mutant("Phong interpolated without perspective", "shaders/phong.vert",
           (("out vec3 v_pos;\nout vec3 v_normal;", "noperspective out vec3 v_pos;\nnoperspective out vec3 v_normal;"),),
           also=(("shaders/surface_frag.glsl", (("in vec3 v_pos;\nin vec3 v_normal;",
                                          "noperspective in vec3 v_pos;\nnoperspective in vec3 v_normal;"),)),)),
    Mutant("Gouraud clamped per vertex", "shaders/lit_vert.glsl",
           (("    v_intensity = illuminate(P, N);", "    v_intensity = clamp(illuminate(P, N), 0.0, 1.0);"),)),
    Mutant("spot smoothstep edges swapped", "shaders/illumination_pars.glsl",
           (("smoothstep(cos_cutoff, cos_inner, cos_g)", "smoothstep(cos_inner, cos_cutoff, cos_g)"),)),
    Mutant("attenuation with d in place of d²", "shaders/illumination_pars.glsl",
           (("denom += att.z * d * d;", "denom += att.z * d;"),)),
    Mutant("spot exponent dropped", "shaders/illumination_pars.glsl",
           (("f *= phong_power(cos_g, exponent);", "f *= phong_power(cos_g, min(exponent, 0.0));"),)),
    Mutant("0⁰ = 0 in the specular power", "shaders/illumination_pars.glsl",
           (("return n == 0.0 ? 1.0 : pow(max(x, 0.0), n);", "return n == 0.0 ? float(x > 0.0) : pow(max(x, 0.0), n);"),)),
    Mutant("Blinn's half vector in place of R", "shaders/illumination_pars.glsl",
           (("    vec3 R = 2.0 * ndotl * N - L;\n    spec = ks * Ip * phong_power(dot(R, V), n);",
             "    vec3 H = normalize(L + V);\n    spec = ks * Ip * phong_power(dot(N, H), n);"),)),
    Mutant("no renormalisation in Phong", "shaders/normals_pars.glsl",
           (("return len > 0.0 ? n / len : vec3(0.0, 0.0, 1.0);", "return len > 0.0 ? n : vec3(0.0, 0.0, 1.0);"),)),
    Mutant("flat lit at a vertex, not the centroid", "shaders/flat.vert",
           (("light_vertex(scene_position(a_centroid), model_normal(a_face_normal));",
             "light_vertex(scene_position(a_pos), model_normal(a_face_normal));"),)),
    Mutant("ambient term dropped", "shaders/illumination_pars.glsl",
           # min(Ia, 0) is 0 for every valid scene, yet keeps the uniform alive: a value bug, not a link error.
           (("    D += u_ambient;", "    D += u_ambient * min(u_ambient.x, 0.0);"),)),
    Mutant("two-sided Phong lights a back face with its front normal", "shaders/surface_frag.glsl",
           (("    if (!gl_FrontFacing) N = -N;\n", ""),), tests=("tests/test_two_sided.py",)),
    Mutant("two-sided flat and Gouraud pick the front side everywhere", "shaders/lit_frag.glsl",
           (("gl_FrontFacing ? v_intensity : v_intensity_back", "gl_FrontFacing ? v_intensity : v_intensity"),),
           tests=("tests/test_two_sided.py",)),
    Mutant("the winding not mirrored with the Y flip", "shadeview/gpu/gl_state.py",
           (('ctx.front_face = self._front_face = "cw" if flip_y else "ccw"', 'ctx.front_face = self._front_face = "ccw"'),),
           tests=("tests/test_two_sided.py",)),
    Mutant("every object drawn with the scene's material", "shadeview/gpu/draw_list.py",
           (("group = (key, scene.material_of(obj), obj.texture, bump, glow, maps)",
             "group = (key, scene.material, obj.texture, bump, glow, maps)"),),
           tests=("tests/test_objects.py",)),
    Mutant("an object's offset from the scene's centre dropped", "shaders/transform_vert.glsl",
           (("    return p + u_offset;", "    return p + u_offset * min(length(u_offset), 0.0);"),),
           tests=("tests/test_objects.py",)),
    Mutant("a frustum plane read with the wrong sign", "shadeview/geometry/frustum.py",
           (("m[3] + m[0], m[3] - m[0]", "m[3] + m[0], m[3] + m[0]"),), tests=("tests/test_objects.py",)),
    Mutant("the surface colour multiplies the specular sum too (Phong)", "shaders/phong.frag",
           (("encode_output(emitted() + colored(D, S));", "encode_output(emitted() + surface_color() * (D + S));"),),
           tests=("tests/test_colors.py",)),
    Mutant("the surface colour taken once per facet in flat shading", "shaders/flat.vert",
           (("    pass_color();\n", "    pass_color();\n#if HAS_VERTEX_COLOR\n    v_color = vec3(1.0);\n#endif\n"),),
           tests=("tests/test_colors.py",)),
    Mutant("flat's and Gouraud's colour applied to the summed intensity", "shaders/lit_frag.glsl",
           (("    return emitted() + colored(D, S);", "    return emitted() + surface_color() * (D + S);"),),
           tests=("tests/test_colors.py",)),
    Mutant("textures not decoded from sRGB", "shadeview/gpu/resources.py",
           (("internal_format=GL_SRGB8_ALPHA8 if alpha else GL_SRGB8)", "internal_format=None)"),),
           tests=("tests/test_color_management.py",)),
    Mutant("the emission map reads the first texture coordinates whatever its set", "shaders/color_frag.glsl",
           (("#define EMISSION_MAP_COORD v_uv2", "#define EMISSION_MAP_COORD v_uv"),),
           tests=("tests/test_uv_sets.py",)),
    Mutant("a band drawn without the whole frame's viewport", "shadeview/gpu/targets.py",
           (("            self.ctx.viewport = self.band_viewport", "            pass"),),
           tests=("tests/test_bands.py",)),
    Mutant("the multisample picture never resolved", "shadeview/gpu/frame_pass.py",
           (("        self.ctx.copy_framebuffer(fbo, ms)", "        pass"),),
           tests=(MSAA,)),
    Mutant("the mask taken from the resolved alpha", "shadeview/gpu/frame_pass.py",
           (("            if samples == 1 or mask or nonfinite:", "            if samples == 1:"),
            ("            if mask or nonfinite:  # one read of all four channels: alpha is the coverage (and the flag)",
             "            if samples > 1:\n"
             "                self._resolved(scene, technique, view, fbo, samples, w, rows, clamp=clamp, cull=cull)\n"
             "            if mask or nonfinite:")),
           tests=(MSAA,)),
    Mutant("the PNG's Up filter restarted in each band", "shadeview/io/writers.py",
           (("            above, done = rows[-1].copy(), done + len(rows)", "            done = done + len(rows)"),),
           tests=("tests/test_bands.py",)),
    Mutant("sRGB-coded vertex colours not decoded in a managed scene", "shaders/color_vert.glsl",
           (("    v_color = srgb_decode(a_color);", "    v_color = a_color;"),),
           tests=("tests/test_color_management.py",)),
    Mutant("texture rows uploaded top first (v flipped)", "shadeview/gpu/resources.py",
           (("img = texture.image[::-1]", "img = texture.image"),), tests=("tests/test_colors.py",)),
    Mutant("sRGB applied to clamp=False output", "shaders/output_frag.glsl",
           (("    vec3 c = min(I, vec3(3.4e38));",
             "    vec3 c = min(I, vec3(3.4e38));\n#if SRGB_OUTPUT\n    c = srgb_encode(c);\n#endif"),)),
    Mutant("a half-pixel shift of the projection", "shadeview/model/view.py",
           (("    return View(origin, view, perspective(cam.fov, width / height, near, far), near, far)",
             "    proj = perspective(cam.fov, width / height, near, far)\n    proj[0, 2] += 1.0 / width\n"
             "    proj[1, 2] += 1.0 / height\n    return View(origin, view, proj, near, far)"),)),
    Mutant("node normals not inverse-transposed", "shadeview/io/loaders/gltf/scene.py",
           (("return normals @ inv_t.T", "return normals @ linear.T"),), tests=("tests/test_gltf_nodes.py",)),
    Mutant("mirrored node keeps its winding", "shadeview/io/loaders/gltf/scene.py",
           (("    if np.linalg.det(t[:3, :3]) < 0:\n        faces = faces[:, [0, 2, 1]]\n", ""),),
           tests=("tests/test_gltf_nodes.py",)),
    Mutant("an inside-out closed file left inside out", "shadeview/model/mesh.py",
           (("        if mesh.signed_volume < 0 and mesh.is_closed:", "        if False:"),),
           tests=("tests/test_loader_repairs.py",)),
    Mutant("creases ignored: every edge smoothed", "shadeview/model/mesh.py",
           (("            if crease is not None and crease < 180.0:", "            if False:"),),
           tests=("tests/test_crease.py",)),
    Mutant("a crease joins faces across any bend", "shadeview/geometry/crease.py",
           (("(cos_between >= math.cos(math.radians(crease_deg)))", "(cos_between >= -1.0)"),),
           tests=("tests/test_crease.py",)),
    Mutant("every readback kept forever (a leak)", "shadeview/gpu/targets.py",
           (('        fbo.read_into(out, components=components, dtype=dtype)\n        return out',
             '        fbo.read_into(out, components=components, dtype=dtype)\n        _KEPT.append(out)\n        return out'),
            ("BAND_BYTES = 256 << 20\n", "BAND_BYTES = 256 << 20\n_KEPT = []\n")),
           tests=("tests/test_stress_inputs.py::test_six_hundred_frames_through_one_renderer_leak_nothing",)),
    Mutant("8-bit pictures read from the float target", "shadeview/gpu/frame_pass.py",
           (('fbo = targets.get("color8" if uint8 else "color", w, rows)',
             'fbo = targets.get("color", w, rows)'),),
           tests=("tests/test_eight_bit.py",)),
    Mutant("8-bit pictures truncated from floats, not rounded", "shadeview/gpu/renderer.py",
           (("        return self.render_frame(scene, shading, cull=cull, uint8=True).color",
             "        return (np.clip(self.render(scene, shading), 0, 1) * 255).astype(np.uint8)"),),
           tests=("tests/test_eight_bit.py",)),
    Mutant("8-bit pictures ignore culling", "shadeview/gpu/renderer.py",
           (("self.render_frame(scene, shading, cull=cull, uint8=True)",
             "self.render_frame(scene, shading, cull=False, uint8=True)"),), tests=("tests/test_eight_bit.py",)),
    Mutant("int uniforms written as floats", "shadeview/gpu/programs.py",
           (("dtype = np.int32 if name in self.ints else np.float32", "dtype = np.float32"),),
           tests=("tests/test_techniques.py",)),
    Mutant("a technique's GLSL edit skipped", "shadeview/gpu/programs.py",
           (('texts = (edit("vert", vert.text), edit("frag", frag.text)) if edit else (vert.text, frag.text)',
             "texts = (vert.text, frag.text)"),), tests=("tests/test_techniques.py",)),
    Mutant("every technique bound with the smooth attributes", "shadeview/gpu/draw_list.py",
           (("self.state.draw(prog, gpu, batch, technique.attributes, technique.layout)",
             'self.state.draw(prog, gpu, batch, ("a_pos", "a_normal", "a_color", "a_uv"), technique.layout)'),)),
    Mutant("mirrored repeat sampled as repeat", "shaders/color_frag.glsl",
           (("uv.x = 1.0 - abs(mod(uv.x, 2.0) - 1.0);", "uv.x = fract(uv.x);"),), tests=("tests/test_file_textures.py",)),
    Mutant("a file's texture wrap modes ignored", "shadeview/io/loaders/materials.py",
           (('Texture(pixels, *hint.wrap, source=', 'Texture(pixels, source='),), tests=("tests/test_file_textures.py",)),
    Mutant("an MTL map's offset and scale ignored", "shadeview/io/loaders/materials.py",
           (("uvs = uvs * np.asarray(hint.scale) + np.asarray(hint.offset)", "uvs = uvs"),),
           tests=("tests/test_file_textures.py",)),
    Mutant("trimesh's stand-in material taken for the file's", "shadeview/io/loaders/materials.py",
           (("if mat is not None and hasattr(visual, \"uv\") and not _made_up(mat):",
             "if mat is not None and hasattr(visual, \"uv\"):"),), tests=("tests/test_real_file_quirks.py",)),
    Mutant("glTF URIs looked up percent-encoded", "shadeview/io/loaders/gltf/buffers.py",
           (("target = inside(self.src, unquote(uri))", "target = inside(self.src, uri)"),),
           tests=("tests/test_real_file_quirks.py",)),
    Mutant("sparse accessor values ignored", "shadeview/io/loaders/gltf/buffers.py",
           (("values[at.astype(np.int64)] = new", "values[at.astype(np.int64)] = values[at.astype(np.int64)]"),),
           tests=GLTF_READER),
    Mutant("normalized glTF integers read raw", "shadeview/io/loaders/gltf/buffers.py",
           (('if acc.get("normalized") and dtype.kind in "iu":', "if False:"),), tests=GLTF_READER),
    Mutant("triangle strips not alternated", "shadeview/io/loaders/gltf/scene.py",
           (("odd = i % 2", "odd = i * 0"),), tests=GLTF_READER),
    Mutant("glTF instances placed at their node alone", "shadeview/io/loaders/gltf/scene.py",
           (("return world @ m", "return np.repeat(world[None], n, axis=0)"),), tests=GLTF_READER),
    Mutant("KHR_texture_transform rotation sign flipped", "shadeview/io/loaders/gltf/materials.py",
           (("[c * u + s * v + ox, -s * u + c * v + oy]", "[c * u - s * v + ox, s * u + c * v + oy]"),),
           tests=GLTF_READER),
    Mutant("TEXCOORD_1 ignored", "shadeview/io/loaders/gltf/materials.py",
           (('n = transform.get("texCoord", info.get("texCoord", 0))', "n = 0"),), tests=GLTF_READER),
    Mutant("glTF emissive strength ignored", "shadeview/io/loaders/gltf/materials.py",
           (("emissive * max(strength, 0.0)", "emissive"),), tests=GLTF_READER),
    Mutant("a metal's ambient taken from b·(1−m)", "shadeview/io/loaders/materials.py",
           (('"ka": tuple(base),', '"ka": tuple(base * (1 - metal)),'),), tests=GLTF_MATERIALS),
    Mutant("a metal's highlight left white", "shadeview/io/loaders/materials.py",
           (("0.04 * (1 - metal) + base * metal", "0.04 * (1 - metal) + np.ones(3) * metal"),), tests=GLTF_MATERIALS),
    Mutant("a glTF normalTexture dropped", "shadeview/io/scene_file.py",
           (("part.texture,\n                          part.normal_map, part.normal_scale, part.emission_map,",
             "part.texture,\n                          None, 1.0, part.emission_map,"),),
           tests=GLTF_MATERIALS),
    Mutant("an MTL norm map dropped", "shadeview/io/loaders/mtl.py",
           (('elif key in ("map_kd", "norm") and name is not None:', 'elif key == "map_kd" and name is not None:'),),
           tests=GLTF_MATERIALS),
    Mutant("a file's tangents ignored", "shadeview/model/mesh.py",
           (("        if self.file_tangents is not None:\n            return self.file_tangents\n", ""),),
           tests=GLTF_MATERIALS),
    Mutant("a mirroring node's tangents keep their w", "shadeview/model/mesh.py",
           (("tangents[:, 3:] * np.sign(np.linalg.det(linear))", "tangents[:, 3:]"),), tests=GLTF_MATERIALS),
    Mutant("specular-glossiness read as metallic-roughness", "shadeview/io/loaders/gltf/materials.py",
           (('return gloss if isinstance(gloss, dict) else None', 'return None'),), tests=GLTF_MATERIALS),
    Mutant("zero-length OBJ normals replaced without a word", "shadeview/io/loaders/trimesh_scene.py",
           (('elif any(n is not None and not (np.einsum("ij,ij->i", n, n) > 0).all() for n in stored):', "elif False:"),),
           tests=("tests/test_loader_repairs.py",)),
    Mutant("MTL Ke dropped", "shadeview/io/loaders/materials.py",
           (('    if emission is not None:\n        keys["ke"] = emission\n', ""),),
           tests=("tests/test_real_file_quirks.py",)),
    Mutant("several objects framed by a sphere around their spheres", "shadeview/model/objects.py",
           (("return Bounds(center, float(np.minimum(around, corner).max()))",
             "return Bounds(center, float(around.max()))"),), tests=("tests/test_real_file_quirks.py",)),
    Mutant("OBJ polygons fanned, as trimesh does", "shadeview/io/loaders/trimesh_scene.py",
           (("copy = triangulated_copy(src)  # concave polygons ear-clipped: trimesh would fan them", "copy = None"),),
           tests=("tests/test_polygons.py",)),
    Mutant("a bridge's twin corner blocks every ear of a ring", "shadeview/io/loaders/polygons.py",
           (("others = [q for q in left if q not in (i, j, l) and not any((xy[q] == xy[e]).all() for e in (i, j, l))]",
             "others = [q for q in left if q not in (i, j, l)]"),), tests=("tests/test_polygons.py",)),
    Mutant("OFF colours dropped, as trimesh drops them", "shadeview/io/loaders/__init__.py",
           (("                    return off.read_off(data)", "                    return None"),),
           tests=("tests/test_off_colours.py",)),
    Mutant("emission dropped", "shaders/emission_frag.glsl",
           (("    return u_emission;", "    return u_emission * min(u_emission.x, 0.0);"),), tests=(MATERIAL_TERMS,)),
    Mutant("emission scaled by the surface colour (Phong)", "shaders/phong.frag",
           (("encode_output(emitted() + colored(D, S));", "encode_output(colored(D + emitted(), S));"),),
           tests=("tests/test_material_terms.py",)),
    Mutant("an unlit material lit", "shadeview/gpu/variants.py",
           (("    if m.unlit:\n        # I = E", "    if False:\n        # I = E"),),
           tests=("tests/test_material_terms.py",),
           also=(("shadeview/gpu/uniforms.py",
                  (("    if m.unlit:\n        if key.ambient:", "    if False:\n        if key.ambient:"),)),)),
    Mutant("a single-sided material's back faces drawn", "shadeview/gpu/variants.py",
           (("    return material.double_sided is False", "    return False"),), tests=("tests/test_material_terms.py",)),
    Mutant("the buffers not culled with their single-sided object", "shadeview/gpu/extra_passes.py",
           (("self.state.cull(self.state.cull_all or culls_back_faces(material))  # as the picture drew it",
             "pass"),), tests=(MATERIAL_TERMS,)),
    Mutant("a normal map's handedness ignored", "shaders/normal_map_frag.glsl",
           (("vec3 B = cross(N, T) * (v_tangent.w < 0.0 ? -1.0 : 1.0);", "vec3 B = cross(N, T);"),), tests=(NORMAL_MAPS,)),
    Mutant("a normal map's scale ignored", "shaders/normal_map_frag.glsl",
           (("    n.xy *= u_normal_scale;", "    n.xy *= max(u_normal_scale, 1.0);"),), tests=(NORMAL_MAPS,)),
    Mutant("a normal map filtered in 8 bits", "shadeview/gpu/resources.py",
           (("(img / 255.0).astype(\"f2\").tobytes(), dtype=\"f2\")", "img.tobytes())"),), tests=(NORMAL_MAPS,)),
    Mutant("an emission map ignored", "shaders/emission_frag.glsl",
           (("    return u_emission * texture(u_emission_map, EMISSION_MAP_COORD).rgb;",
             "    return u_emission * max(texture(u_emission_map, EMISSION_MAP_COORD).rgb, vec3(1.0));"),),
           tests=(MATERIAL_TERMS,)),
    Mutant("an unlit glTF material's kd left at b·(1 − m)", "shadeview/io/loaders/gltf/materials.py",
           (('            keys["kd"] = keys["ka"]\n', '            pass\n'),), tests=("tests/test_gltf_reader.py",)),
    Mutant("a glTF emissiveTexture dropped", "shadeview/io/loaders/gltf/materials.py",
           (("        return None if uvs is None else (picture, uvs)\n", "        return None\n"),),
           tests=("tests/test_gltf_reader.py",)),
    Mutant("a glTF camera looking down its node's +Z", "shadeview/io/loaders/gltf/scene.py",
           (("world[:3, :3] @ [0.0, 0.0, -1.0]", "world[:3, :3] @ [0.0, 0.0, 1.0]"),), tests=("tests/test_gltf_cameras.py",)),
    Mutant("a mask's cut-off compared with <=, not <", "shaders/alpha_frag.glsl",
           (("if (opacity() < u_alpha_cutoff) discard;", "if (opacity() <= u_alpha_cutoff) discard;"),), tests=(ALPHA,)),
    Mutant("a mask cut out of the picture but not of the buffers", "shadeview/gpu/variants.py",
           (('if (buffers or stage == "shadow") and m.alpha_mode == "mask":',
             'if stage == "shadow" and m.alpha_mode == "mask":'),), tests=(ALPHA,)),
    Mutant("a texture's alpha dropped from the opacity", "shaders/alpha_frag.glsl",
           (("    return u_alpha * diffuse_texel().a;", "    return u_alpha * max(diffuse_texel().a, 1.0);"),),
           tests=(ALPHA,)),
    Mutant("blended objects drawn front to back", "shadeview/gpu/draw_list.py",
           (("blended.sort(key=lambda item: -item[0])", "blended.sort(key=lambda item: item[0])"),),
           tests=(ALPHA + "::test_blended_objects_are_drawn_back_to_front",)),
    Mutant("blended objects drawn in the scene's order, among the opaque ones", "shadeview/gpu/draw_list.py",
           (('            if (blends(scene.material_of(obj)) or getattr(key, "transmission", False)) and mask is None:',
             "            if False:"),), tests=(ALPHA,)),
    Mutant("blended objects write depth", "shadeview/gpu/gl_state.py",
           (("        ctx.fbo.depth_mask = False\n", "        ctx.fbo.depth_mask = True\n"),),
           tests=(ALPHA + "::test_the_faces_of_one_blended_object_are_not_sorted_and_write_no_depth",)),
    Mutant("PNG written in place, not atomically", "shadeview/io/writers.py",
           (('    atomic_write(path, png if suffix == ".png" else npy)',
             '    png(open(path, "wb")) if suffix == ".png" else atomic_write(path, npy)'),),
           tests=("tests/test_atomic_writes.py",)),
    Mutant("scene files nested without a bound", "shadeview/io/scene_file.py",
           (("if _depth(data) > MAX_NESTING:", "if False:"),), tests=(INPUT_GUARDS,)),
    Mutant("a picture decoded whatever its size", "shadeview/model/texture.py",
           (("if max(w, h) > MAX_PICTURE_SIDE or w * h > cap:", "if False:"),), tests=(INPUT_GUARDS,)),
    Mutant("a FIFO read as a file", "shadeview/core/files.py",
           (("    if stat.S_ISREG(mode):\n        return None\n", "    return None\n"),), tests=(INPUT_GUARDS,)),
    Mutant("a model's files read outside its folder", "shadeview/core/files.py",
           (("if real == root or real.startswith(root.rstrip(os.sep) + os.sep):", "if True:"),), tests=(INPUT_GUARDS,)),
    Mutant("a Host of another name served", "shadeview/web/server.py",
           (("if not host_allowed(request.host, self.names):", "if False:"),), tests=(SERVE_GUARDS,)),
    Mutant("no cap on sessions", "shadeview/web/server.py",
           (("full = len(self.sockets) + self._joining >= MAX_SESSIONS", "full = False"),), tests=(SERVE_GUARDS,)),
    Mutant("aiohttp's errors logged with their tracebacks", "shadeview/web/server.py",
           (("logger=server_logger(server.bad_requests), keepalive", "keepalive"),), tests=(SERVE_GUARDS,)),
    Mutant("a batch writes into a folder that is not a batch output", "shadeview/batch/output.py",
           (("            if entries:\n", "            if False:\n"),),
           tests=(f"{BATCH_BOUNDS}::test_a_folder_that_is_not_a_batch_output_is_refused_and_left_untouched",)),
    Mutant("a batch's temporary folder kept when its run ends", "shadeview/batch/output.py",
           (("        shutil.rmtree(self.tmp, ignore_errors=True)\n", "        pass\n"),),
           tests=(f"{BATCH_BOUNDS}::test_a_terminated_run_removes_its_temporary_files_and_stops_its_workers",)),
    Mutant("a batch job that cannot store its record keeps its files", "shadeview/batch/worker.py",
           (("        remove_outputs(manifest, job)\n        raise\n", "        raise\n"),),
           tests=(f"{BATCH_BOUNDS}::test_a_job_whose_record_cannot_be_written_leaves_no_files",)),
    Mutant("a batch's job limit not checked", "shadeview/batch/run.py",
           (("    if n > max_jobs:\n", "    if False:\n"),),
           tests=(f"{BATCH_BOUNDS}::test_max_jobs_raises_the_limit_and_lowers_it",)),
    Mutant("instance normals under the model matrix, not its inverse transpose", "shaders/transform_vert.glsl",
           (("return normalize(a_normal_matrix * n);", "return normalize(mat3(a_model) * n);"),), tests=INSTANCING),
    Mutant("a mirroring instance drawn with the frame's front face", "shadeview/gpu/gl_state.py",
           (('self.ctx.front_face = "ccw" if self._front_face == "cw" else "cw"', "pass"),), tests=INSTANCING),
    Mutant("a mirroring instance's tangents keep their w", "shaders/transform_vert.glsl",
           (("determinant(a) < 0.0 ? -t.w : t.w", "t.w"),), tests=INSTANCING),
    Mutant("every instance's facets numbered from 0", "shaders/face_id.frag",
           (("    face += v_face_base;\n", ""),), tests=INSTANCING),
    Mutant("the inspector's ray through the pixel's corner, not its centre", "shadeview/model/surface_point.py",
           (("ndc_x = 2.0 * (x + 0.5) / width - 1.0", "ndc_x = 2.0 * x / width - 1.0"),), tests=EXPLAIN),
    Mutant("the inspector forgets the surface colour", "shadeview/lesson/explain.py",
           (("unclamped = emission + C * D + S", "unclamped = emission + D + S"),), tests=EXPLAIN),
    Mutant("the inspector lights a back face with its front's normal", "shadeview/lesson/explain.py",
           (("sign = -1.0 if (two_sided and point.back) else 1.0", "sign = 1.0"),), tests=EXPLAIN),
    Mutant("the inspector's pictures read from the quad's first pixel", "shadeview/gpu/picking.py",
           (("px = self.targets.read(fbo, 2, 2, 4)[y - y0, x - x0]", "px = self.targets.read(fbo, 2, 2, 4)[0, 0]"),),
           tests=EXPLAIN),
    Mutant("the inspector's pictures read in a quad of their own", "shadeview/gpu/picking.py",
           (("x0, y0 = x - x % 2, y - y % 2", "x0, y0 = x, y"),
            ("px = self.targets.read(fbo, 2, 2, 4)[y - y0, x - x0]", "px = self.targets.read(fbo, 2, 2, 4)[0, 0]")),
           tests=EXPLAIN),
    Mutant("the inspector ignores the GPU's bent normal", "shadeview/lesson/explain.py",
           (("if obj.normal_map is not None and sampled is not None:", "if False:"),), tests=EXPLAIN),
    Mutant("a shadow mask calls a cast shadow lit", "shaders/illumination_pars.glsl",
           (("visibility_point(i, P, ndotl) > 0.0 ? 0.0 : 2.0", "visibility_point(i, P, ndotl) > 0.0 ? 0.0 : 0.0"),),
           tests=("tests/test_shadows.py::test_the_shadow_masks_are_the_shadow_rays",)),
    Mutant("shadow masks of several bands keep the last band's", "shadeview/gpu/frame_pass.py",
           (("masks[i][y0:y0 + rows] = band", "masks[i][:rows] = band"),),
           tests=("tests/test_shadows.py::test_the_shadow_masks_in_bands_are_the_whole_frames",)),
    Mutant("the inspector ignores cast shadows", "shadeview/lesson/explain.py",
           (('if getattr(light, "shadows", False) and traceable(scene):', 'if False:'),),
           tests=("tests/test_explain.py::test_the_panel_knows_the_cast_shadows",)),
    Mutant("the pick reads its row from the bottom", "shadeview/gpu/picking.py",
           (("read(viewport=(x, y, 1, 1)", "read(viewport=(x, h - 1 - y, 1, 1)"),), tests=EXPLAIN),
    Mutant("the specular term put into the diffuse one", "shadeview/lesson/terms.py",
           (('"diffuse": ("kd",)', '"diffuse": ("kd", "ks")'),), tests=TERMS),
    Mutant("a shadow map's depth comparison flipped", "shaders/shadows_pars.glsl",
           (("return depth - bias > stored ? 0.0 : 1.0;", "return depth - bias < stored ? 0.0 : 1.0;"),),
           tests=SHADOWS),
    # A millionth of a texel, not 0: the program keeps its uniforms, so the picture, not the uniform check, fails.
    Mutant("a shadow map compared without its bias", "shaders/shadows_pars.glsl",
           (("float bias = texel * (SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE * tan_theta);",
             "float bias = 1e-6 * texel + 0.0 * tan_theta;"),),
           tests=SHADOWS),
    Mutant("every light's interpolated shadow coordinates taken in the first view", "shaders/shadows_pars.glsl",
           (("v_dir_shadow[i] = shadow_coords(max(u_dir_shadow_view[i], 0), P);", "v_dir_shadow[i] = shadow_coords(0, P);"),),
           tests=("tests/test_shadows.py::test_several_lights_cast_their_own_shadows",)),
    Mutant("a cut-out casts the shadow of its whole sheet", "shadeview/gpu/variants.py",
           (('        if (buffers or stage == "shadow") and m.alpha_mode == "mask":',
             '        if buffers and m.alpha_mode == "mask":'),),
           tests=("tests/test_shadows.py::test_a_masks_holes_let_the_light_through",)),
    Mutant("the inspector's shadow rays stop at a mask's holes", "shadeview/lesson/explain.py",
           (('        if scene.material_of(obj).alpha_mode == "mask":', "        if False:"),),
           tests=("tests/test_explain.py::test_the_panels_shadow_rays_pass_through_a_masks_holes",)),
    Mutant("shadow maps fitted to the first object's sphere, not the scene's", "shadeview/gpu/shadows.py",
           (("    radius = max(float(radius), 1e-12)", "    radius = max(float(scene.objects[0].extent.radius), 1e-12)"),),
           tests=SHADOWS),
    # The course's slides, --set and explain's inputs (issue 29).
    Mutant("the French captions are the English ones", "shadeview/lesson/slides/__init__.py",
           (('return s.caption_fr if lang == "fr" else s.caption', "return s.caption"),), tests=SLIDE_LIST),
    Mutant("a scene file's caption is not drawn", "shadeview/cli/render.py",
           (("return image if caption is None else captioned(image, caption)", "return image"),), tests=OVERRIDES),
    Mutant("--set material.KEY misses the objects' own materials", "shadeview/io/overrides.py",
           (("if own is not None or not also_default:", "if not also_default:"),), tests=OVERRIDES),
    Mutant("--set ambient=V adds no ambient light to a scene without one", "shadeview/io/overrides.py",
           (("        lights.insert(0, AmbientLight(ia))\n", "        pass\n"),), tests=OVERRIDES),
    Mutant("explain's inputs give a spot's cutoff as its inner angle", "shadeview/lesson/givens.py",
           (('item |= {"inner": light.inner_deg,', 'item |= {"inner": light.cutoff,'),), tests=EXPLAIN_INPUTS),
    Mutant("explain does not say Gouraud's values are interpolated", "shadeview/lesson/explain.py",
           (("cos_gamma=None if at[0].cos_gamma is None else float(mix(\"cos_gamma\")), interpolated=True)",
             "cos_gamma=None if at[0].cos_gamma is None else float(mix(\"cos_gamma\")), interpolated=False)"),),
           tests=EXPLAIN_INPUTS),
    # Every size, count and limit refused up front (issue 31, items 4, 5 and 7).
    Mutant("a frame of 0 pixels a side let through", "shadeview/model/settings.py",
           (("    if w < 1 or h < 1:\n", "    if w < 0 or h < 0:\n"),),
           tests=("tests/test_limits.py::test_the_notebook_refuses_a_bad_size_at_once_before_the_gl",)),
    Mutant("a scene's lights checked one by one before they are counted", "shadeview/model/lights.py",
           (("    check_light_count(lights, source)\n    out = []", "    out = []"),),
           tests=("tests/test_limits.py::test_a_hundred_thousand_lights_are_refused_before_each_is_checked",)),
    Mutant("the lights left for the GL's linker to count", "shadeview/gpu/renderer.py",
           (("        self.check(scene)\n        return technique", "        return technique"),),
           tests=("tests/test_limits.py::test_mixed_lights_name_the_type_that_takes_most",)),
    Mutant("a shadow caster past its type's bitmask let through", "shadeview/gpu/limits.py",
           (("for i in range(MAX_SHADOW_LIGHTS, len(lights)):", "for i in range(MAX_SHADOW_LIGHTS + 2, len(lights)):"),),
           tests=("tests/test_limits.py::test_a_shadow_caster_past_its_types_bitmask_is_refused_before_any_compile",)),
    Mutant("a GLB's header length not checked", "shadeview/io/loaders/gltf/buffers.py",
           (("    if declared != len(data):", "    if False:"),),
           tests=("tests/test_limits.py::test_a_glb_whose_header_length_disagrees_with_the_file_is_refused",)),
    Mutant("a loop of symbolic links called a missing file", "shadeview/core/files.py",
           (("        if exc.errno == errno.ELOOP:", "        if False:"),),
           tests=("tests/test_limits.py::test_a_mesh_scene_or_picture_in_a_loop_of_links_is_named_a_loop",)),
    Mutant("a fresh batch said to check an earlier run", "shadeview/batch/run.py",
           (("len(jobs) >= 100_000 and output.resumed:",
             'len(jobs) >= 100_000 and os.path.isdir(os.path.join(manifest.out, ".batch")):'),),
           tests=("tests/test_limits.py::test_a_fresh_batch_of_100000_jobs_does_not_check_for_an_earlier_run",)),
    Mutant("a key lost behind a flood of drags", "shadeview/web/session.py",
           (("            if self._keys < MAX_PENDING_KEYS:", "            if len(self._pending) < MAX_PENDING:"),),
           tests=("tests/test_serve_session.py::test_a_key_after_2000_drags_gets_its_frame_and_the_drags_their_whole_move",)),
    Mutant("the figure mirrors L about the surface, not about N", "shadeview/lesson/diagram.py",
           (("R=flat(rn) if lit else None", "R=flat(ln) * (1.0, -1.0) if lit else None"),), tests=DIAGRAM),
    Mutant("the figure's θ is its averaged arrows', not explain's N·L", "shadeview/lesson/diagram.py",
           (("    ndotl = float(np.dot(n, ln)) if ndotl is None else float(ndotl)",
             "    ndotl = float(np.dot(n, ln))"),), tests=DIAGRAM),
    Mutant("the page's inspector message carries no figure", "shadeview/web/frames.py",
           (('"diagram": _diagram(found, shown)}', "}"),), tests=DIAGRAM),
    # glTF's own lights (KHR_lights_punctual), their range window and cone falloff, exposure and tone map.
    Mutant("the range window twice as wide", "shaders/illumination_pars.glsl",
           (("    float x = d / range;", "    float x = d / (2.0 * range);"),), tests=GLTF_LIGHTS),
    Mutant("glTF's spot falloff smoothed like the classic spot's", "shaders/illumination_pars.glsl",
           (("    return t * t;\n#endif", "    return t * t * (3.0 - 2.0 * t);\n#endif"),), tests=GLTF_LIGHTS),
    Mutant("exposure applied as its square root", "shaders/output_frag.glsl",
           (("    I *= u_exposure;", "    I *= sqrt(u_exposure);"),), tests=GLTF_LIGHTS),
    Mutant("Khronos PBR Neutral desaturates toward white, not the new peak", "shaders/output_frag.glsl",
           (("    return mix(c, vec3(new_peak), g);", "    return mix(c, vec3(1.0), g);"),), tests=GLTF_LIGHTS),
    Mutant("a file's light looks down its node's +Z", "shadeview/io/loaders/gltf/lights.py",
           (("forward = world[:3, :3] @ np.array([0.0, 0.0, -1.0])", "forward = world[:3, :3] @ np.array([0.0, 0.0, 1.0])"),),
           tests=GLTF_LIGHTS),
    Mutant("a file's light intensity read without its colour", "shadeview/io/loaders/gltf/lights.py",
           (("    ip = tuple(float(v) for v in color * intensity)", "    ip = (intensity,) * 3"),), tests=GLTF_LIGHTS),
    Mutant("a file's spot cone angles taken as degrees", "shadeview/io/loaders/gltf/lights.py",
           (("cutoff=math.degrees(outer),", "cutoff=min(outer * 100, 90.0),"),), tests=GLTF_LIGHTS),
    Mutant("the file's lights win over the scene file's", "shadeview/io/scene_file.py",
           (('    if top["lights"] is None and placed:', "    if placed:"),), tests=GLTF_LIGHTS),
    Mutant("the note of whose lights the picture has is not printed", "shadeview/cli/notes.py",
           (("    if scene.lights_note:\n        note(", "    if not scene:\n        note("),), tests=GLTF_LIGHTS),
    Mutant("explain clamps without the exposure and the tone map", "shadeview/lesson/explain.py",
           (("np.clip(exposed(unclamped, scene.render), 0.0, 1.0)", "np.clip(unclamped, 0.0, 1.0)"),), tests=GLTF_LIGHTS),
    # Loaders (issue 30, items 5-7): MTL Tr, warnings once, orthographic cameras, the still pose, Draco.
    Mutant("MTL Tr 1 alone read as fully transparent", "shadeview/io/loaders/materials.py",
           (('        if key == "tr" and alpha <= 0.0:', "        if False:"),),
           tests=("tests/test_alpha.py::test_mtl_tr_1_alone_is_drawn_opaque_with_one_warning",)),
    Mutant("a warning given again when a file is read twice", "shadeview/core/errors.py",
           (("    if message in _GIVEN:\n        return\n", ""),),
           tests=("tests/test_gltf_cameras.py::test_the_command_line_takes_either_camera_of_a_mixed_file_and_warns_once",)),
    Mutant("an orthographic file camera drawn in perspective", "shadeview/model/view.py",
           (("    if cam.ortho_half_height is not None:\n", "    if False:\n"),),
           tests=("tests/test_gltf_cameras.py::test_an_orthographic_file_camera_draws_the_square_at_its_analytic_size",)),
    Mutant("glTF ymag read as the orthographic view's full height", "shadeview/io/loaders/gltf/scene.py",
           (("    return FileCamera(*_camera_pose(world, src, index), 45.0, near, zfar, ymag)",
             "    return FileCamera(*_camera_pose(world, src, index), 45.0, near, zfar, ymag / 2)"),),
           tests=("tests/test_gltf_cameras.py::test_an_orthographic_file_camera_draws_the_square_at_its_analytic_size",)),
    Mutant("the mesh's morph weights win over the node's", "shadeview/io/loaders/gltf/poses.py",
           (('    weights = node.get("weights", mesh.get("weights"))',
             '    weights = mesh.get("weights", node.get("weights"))'),),
           tests=("tests/test_gltf_poses.py::test_morph_targets_at_their_default_weights",)),
    Mutant("a morph target's normal deltas left out", "shadeview/io/loaders/gltf/poses.py",
           (("            if base is None or key not in target:",
             '            if base is None or key not in target or key == "NORMAL":'),),
           tests=("tests/test_gltf_poses.py::test_morph_targets_at_their_default_weights",)),
    Mutant("a skin posed without its inverse bind matrices", "shadeview/io/loaders/gltf/poses.py",
           (("        out[i] = worlds[joint] @ ibm[i]", "        out[i] = worlds[joint]"),),
           tests=("tests/test_gltf_poses.py::test_a_skin_is_posed_by_its_joints_rest_transforms_and_inverse_bind_matrices",)),
    Mutant("a skin placed by its node's transform as well", "shadeview/io/loaders/gltf/scene.py",
           (("        matrices = poses.joint_matrices(self.buffers, skin, worlds, where)",
             "        matrices = worlds[int(where[6:-1])] @ poses.joint_matrices(self.buffers, skin, worlds, where)"),),
           tests=("tests/test_gltf_poses.py::test_a_skin_is_posed_by_its_joints_rest_transforms_and_inverse_bind_matrices",)),
    Mutant("animations dropped without a word", "shadeview/io/loaders/gltf/scene.py",
           (("        if isinstance(animations, list) and animations:", "        if False:"),),
           tests=("tests/test_gltf_poses.py::test_animations_are_not_played_and_one_warning_says_so",)),
    Mutant("Draco attributes read by their order in the map, not their unique ids", "shadeview/io/loaders/gltf/draco.py",
           (("attr = mesh.get_attribute_by_unique_id(uid) if isinstance(uid, int)",
             "attr = mesh.get_attribute_by_unique_id(list(ids).index(name)) if isinstance(uid, int)"),),
           tests=("tests/test_gltf_draco.py::test_a_draco_file_equals_the_uncompressed_mesh_within_its_quantization",)),
    Mutant("a meshopt view's filter left unapplied", "shadeview/io/loaders/gltf/meshopt.py",
           (('            elif filt == "EXPONENTIAL":\n                out = mo.decode_filter_exp(out, count, stride)',
             '            elif filt == "EXPONENTIAL":\n                pass'),),
           tests=("tests/test_gltf_meshopt.py::test_a_meshopt_file_decodes_to_the_uncompressed_mesh",)),
    Mutant("meshopt's 2-byte indices read as 4-byte ones", "shadeview/io/loaders/gltf/meshopt.py",
           (("            out = out.view(np.uint16)[:count] if stride == 2 else out", "            out = out"),),
           tests=("tests/test_gltf_meshopt.py::test_a_meshopt_file_decodes_to_the_uncompressed_mesh",)),
    Mutant("a Draco primitive's indices read from its empty accessor", "shadeview/io/loaders/gltf/draco.py",
           (('    if "indices" in prim:\n        faces = np.asarray(mesh.faces)',
             '    if False:\n        faces = np.asarray(mesh.faces)'),),
           tests=("tests/test_gltf_draco.py::test_a_draco_file_equals_the_uncompressed_mesh_within_its_quantization",)),
    # Clean exits everywhere (issue 31, item 3).
    Mutant("a signal raised inside the window's callbacks", "shadeview/viewer/app.py",
           (("    previous = {sig: signal.signal(sig, end) for sig in (signal.SIGINT, signal.SIGTERM)}",
             "    previous = {}"),),
           tests=("tests/test_exits.py::test_view_signalled_inside_a_glfw_callback_quits_in_one_line",)),
    Mutant("SIGTERM left to kill the command on the spot", "shadeview/cli/__init__.py",
           (("        signal.signal(signal.SIGTERM, _terminate)\n", "        pass\n"),),
           tests=("tests/test_exits.py::test_serve_stopped_while_it_starts_is_one_line_or_none",)),
    Mutant("asyncio's accept retries left to storm when descriptors run out", "shadeview/web/server.py",
           (("super()._accept_connection(protocol_factory, sock, sslcontext, server, 1, *rest)",
             "super()._accept_connection(protocol_factory, sock, sslcontext, server, backlog, *rest)"),),
           tests=("tests/test_quiet_server.py::test_out_of_descriptors_is_one_line_per_two_seconds_and_the_server_comes_back",)),
    # --- illumination models (issue 30, item 1): blinn and pbr beside phong ---
    Mutant("Blinn's lobe reads V·H for N·H", "shaders/illumination_pars.glsl",
           (("phong_power(dot(N, half_vector(L, V, N)), n)", "phong_power(dot(V, half_vector(L, V, N)), n)"),),
           tests=(ILLUM + "::test_matches_the_float64_reference",)),
    Mutant("pbr's D with its denominator unsquared", "shaders/brdf_pars.glsl",
           (("float spec = a2 * nl / (t * t * g);", "float spec = a2 * nl / (t * g);"),),
           tests=(ILLUM + "::test_pbr_directional_term_is_the_specifications",)),
    Mutant("pbr's visibility drops its N·V factor", "shaders/brdf_pars.glsl",
           (("* (nv + sqrt(a2 + b * nv * nv));", "* 2.0;"),),
           tests=(ILLUM + "::test_pbr_directional_term_is_the_specifications",)),
    Mutant("pbr's Schlick power 4 for 5", "shaders/brdf_pars.glsl",
           (("float s = u2 * u2 * u;", "float s = u2 * u2;"),),
           tests=(ILLUM + "::test_pbr_directional_term_is_the_specifications",)),
    Mutant("pbr's punctual light without its π", "shaders/brdf_pars.glsl",
           (("float spec = a2 * nl / (t * t * g);", "float spec = a2 * nl / (PI * t * t * g);"),),
           tests=(ILLUM + "::test_pbr_directional_term_is_the_specifications",)),
    Mutant("pbr's ambient diffuse reads the table's A for E_d", "shaders/brdf_pars.glsl",
           (("D += Ia * t.z;", "D += Ia * t.x;"),),
           tests=(ILLUM + "::test_matches_the_float64_reference",)),
    Mutant("pbr's base colour not multiplied by C", "shaders/brdf_pars.glsl",
           (("vec3 base = u_base_color * C;", "vec3 base = u_base_color;"),),
           tests=(ILLUM + "::test_a_surface_colour_multiplies_the_base_colour",)),
    Mutant("Gouraud's third pbr sum dropped", "shaders/lit_vert.glsl",
           (("    v_specular0 = pbr_B;\n#endif\n#if TWO_SIDED", "    v_specular0 = vec3(0.0);\n#endif\n#if TWO_SIDED"),),
           tests=(ILLUM + "::test_a_surface_colour_multiplies_the_base_colour",)),
    Mutant("pbr's dielectric f0 ignores the ior", "shadeview/gpu/uniforms.py",
           (('"u_f0": np.array(dielectric_f0(float(m.ior)))', '"u_f0": np.array(0.04)'),),
           tests=(ILLUM + "::test_matches_the_float64_reference",)),
    Mutant("the key drops the material's illumination", "shadeview/gpu/variants.py",
           (("        illumination=illumination,\n", ""),), tests=(ILLUM + "::test_each_model_is_its_own_picture",)),
    Mutant("the albedo table read with its axes swapped", "shadeview/gpu/uniforms.py",
           (("row = tab[:, j] * (1.0 - f) + tab[:, j + 1] * f", "row = tab[j] * (1.0 - f) + tab[j + 1] * f"),),
           tests=(ILLUM + "::test_a_metal_under_the_ambient_light_shows_its_base_colour_times_its_albedo",)),
    Mutant("a pbr table's wrong keys pass in silence", "shadeview/model/materials.py",
           (('            raise S.Invalid(f"{where}.{key}", f"not read by illumination {model!r}, which reads "\n'
             '                                              f"{\', \'.join(MODEL_KEYS[model])}")', "            pass"),),
           tests=(ILLUM + "::test_a_scene_file_names_each_model_with_its_own_keys",)),
    Mutant("--illumination read and not applied", "shadeview/cli/inputs.py",
           (("        scene = scene.with_illumination(args.illumination)", "        scene = scene"),),
           tests=(ILLUM + "::test_the_command_line_overrides_every_materials_model",)),
    Mutant("the viewer's key cycles nothing", "shadeview/viewer/state.py",
           (("        self.base = self.base.with_illumination(following)\n", ""),),
           tests=(ILLUM + "::test_the_viewer_key_cycles_the_model_and_the_status_line_names_it",)),
    Mutant("glTF materials mapped into the classic model only", "shadeview/io/loaders/gltf/materials.py",
           (("keys.update(self._brdf_keys(pbr, extensions) if gloss is None", "keys.update({} if gloss is None"),),
           tests=(ILLUM + "::test_a_gltf_material_is_pbr_with_its_factors_and_matches_the_reference",)),
    Mutant("a glTF file's model wins over the scene's [material]", "shadeview/io/loaders/records.py",
           (('frozenset(keys) - {"illumination"}', "frozenset(keys)"),),
           tests=(ILLUM + "::test_the_classic_mapping_stays_as_illumination_phong",)),
    Mutant("explain's pbr F with Schlick's power 4", "shadeview/lesson/illumination.py",
           (("((1 - np.minimum(np.abs(hv), 1.0)) ** 5)", "((1 - np.minimum(np.abs(hv), 1.0)) ** 4)"),),
           tests=(ILLUM + "::test_the_panel_of_each_model_is_the_rendered_pixel",)),
    Mutant("pbr's terms split as the classic coefficients", "shadeview/lesson/terms.py",
           (('    lobes = ["direct"] if has_pbr(scene) else ["diffuse", "specular"]',
             '    lobes = ["diffuse", "specular"]'),),
           tests=(ILLUM + "::test_the_terms_add_up_to_the_render_in_each_model",)),
    # --- materials per texel (issue 30, item 2): glTF's metallic-roughness and occlusion pictures ---
    Mutant("the metallic-roughness picture's blue and green swapped", "shaders/material_maps_pars.glsl",
           (("    pbr_set_texel(mr.b, mr.g);", "    pbr_set_texel(mr.g, mr.b);"),),
           tests=(TEXEL + "::test_a_half_metal_picture_matches_the_reference",)),
    Mutant("the occlusion picture ignored", "shaders/illumination_pars.glsl",
           (("    pbr_ambient(N, V, u_ambient * pbr_occlusion, D, S);", "    pbr_ambient(N, V, u_ambient, D, S);"),),
           tests=(TEXEL + "::test_a_half_metal_picture_matches_the_reference",)),
    Mutant("flat reads the material pictures at a facet's first corner", "shadeview/gpu/gpu_mesh.py",
           (("            data[: self.n_faces] = getattr(m, name[14:])[m.faces].mean(axis=1)",
             "            data[: self.n_faces] = getattr(m, name[14:])[m.faces][:, 0]"),),
           tests=(TEXEL + "::test_a_half_metal_picture_matches_the_reference",)),
    Mutant("Gouraud's per-vertex metallic not interpolated", "shaders/lit_pars.glsl",
           (("LIT_INTERPOLATION LIT_DIRECTION float v_pbr_metallic;", "flat LIT_DIRECTION float v_pbr_metallic;"),),
           tests=(TEXEL + "::test_a_half_metal_picture_matches_the_reference",)),
    Mutant("a glTF file's metallic-roughness picture dropped", "shadeview/io/loaders/gltf/materials.py",
           (('        packed = self._data_map(pbr.get("metallicRoughnessTexture"), index, uv_sets) if gloss is None else None',
             '        packed = None'),),
           tests=(TEXEL + "::test_a_gltf_files_pictures_are_read_per_texel_not_averaged",)),
    Mutant("KHR_materials_specular's factors not applied to f0", "shadeview/gpu/variants.py",
           (("        f0_color=illumination == 2 and (m.specular != 1.0 or tuple(m.specular_color) != (1.0, 1.0, 1.0)),",
             "        f0_color=False,"),),
           tests=(TEXEL + "::test_a_specular_colour_and_factor_scale_f0_as_the_reference",)),
    # --- specgloss: KHR_materials_pbrSpecularGlossiness converted to metallic-roughness per texel under pbr ---
    Mutant("specgloss: the specularGlossinessTexture not read", "shadeview/io/loaders/gltf/materials.py",
           (('            specular = None if specular_uvs is None else self._texture(info["index"], index)',
             '            specular = None'),),
           tests=(SPECGLOSS + "::test_the_metal_half_is_read_per_texel",)),
    Mutant("specgloss: the base colour blended by m, not m²", "shadeview/io/loaders/gltf/specgloss.py",
           (("(from_specular - from_diffuse) * m * m", "(from_specular - from_diffuse) * m"),),
           tests=(SPECGLOSS + "::test_any_material_comes_back_within_the_measured_bounds",)),
    # --- glass (issue 30, item 4): KHR_materials_transmission and _volume as thin glass under pbr ---
    Mutant("glass keeps its whole diffuse part", "shaders/brdf_pars.glsl",
           (("c_diff * (1.0 - f0) * D * (1.0 - u_transmission)", "c_diff * (1.0 - f0) * D"),),
           tests=(GLASS + "::test_a_glass_sphere_shows_the_square_behind_as_the_reference_does",)),
    Mutant("glass lets behind through untinted by its base colour", "shaders/transmission_frag.glsl",
           (("a * u_transmission * base * (1.0 - u_metallic)", "a * u_transmission * (1.0 - u_metallic)"),),
           tests=(GLASS + "::test_a_glass_sphere_shows_the_square_behind_as_the_reference_does",)),
    Mutant("glass's blender lays it over behind as an opaque layer", "shadeview/gpu/gl_state.py",
           (("ctx.blend_func = (moderngl.ONE, GL_SRC1_COLOR, moderngl.ONE, moderngl.ONE)",
             "ctx.blend_func = (moderngl.ONE, GL_ONE_MINUS_SRC1_ALPHA, moderngl.ONE, moderngl.ONE)"),),
           tests=(GLASS + "::test_a_glass_sphere_shows_the_square_behind_as_the_reference_does",)),
    Mutant("the volume's tint at half the thickness", "shaders/transmission_frag.glsl",
           (("(1.0 - u_metallic) * u_volume_tint, 1.0)", "(1.0 - u_metallic) * sqrt(u_volume_tint), 1.0)"),),
           tests=(GLASS + "::test_a_volume_tints_what_the_glass_lets_through",)),
    Mutant("a glTF volume's attenuationDistance not read", "shadeview/io/loaders/gltf/materials.py",
           (("attenuation_distance=distance if distance > 0 else 0.0,", "attenuation_distance=0.0,"),),
           tests=(GLASS + "::test_the_glass_keys_come_from_the_file_with_one_warning",)),
    Mutant("glass drawn without its warning", "shadeview/io/loaders/gltf/materials.py",
           (('if keys["transmission"] > 0 and not self._warned_glass:',
             'if keys["transmission"] > 1 and not self._warned_glass:'),),
           tests=(GLASS + "::test_the_glass_keys_come_from_the_file_with_one_warning",)),
    # --- glass's thickness and transmission pictures read per texel (KHR_materials_volume's thicknessTexture,
    # KHR_materials_transmission's transmissionTexture): the wrong channel, and the thickness picture not read ---
    Mutant("glass's thickness read from its picture's red", "shaders/material_maps_pars.glsl",
           (("THICKNESS_MAP_UV2 != 0 ? uv2 : uv).g);", "THICKNESS_MAP_UV2 != 0 ? uv2 : uv).r);"),),
           tests=(GLASS_PICTURES + "::test_a_thickness_picture_tints_only_where_it_is_thick",)),
    Mutant("glass's thickness picture not read (the factor's tint everywhere)", "shadeview/gpu/variants.py",
           (("        thickness_map=thick is not None,", "        thickness_map=False,"),),
           tests=(GLASS_PICTURES + "::test_a_thickness_picture_tints_only_where_it_is_thick",)),
    # The soak (issue 31, item 6): a cache that keeps everything, one that forgets without releasing, and the
    # two leaks the soak found.
    Mutant("soak: the texture cache keeps every picture", "shadeview/gpu/resources.py",
           (("        while len(self.textures) > MAX_CACHED_TEXTURES:", "        while len(self.textures) > 10**9:"),),
           tests=(SOAK,)),
    Mutant("soak: an evicted texture left on the GL", "shadeview/gpu/resources.py",
           (("self.textures.popitem(last=False)[1][1].release()", "self.textures.popitem(last=False)"),),
           tests=(SOAK,)),
    Mutant("soak: a mesh's normal lines uploaded again for each program", "shadeview/gpu/gpu_mesh.py",
           (("            buf = self._buffers.get(name)\n", "            buf = None\n"),),
           tests=("tests/test_soak.py::test_a_meshs_normal_lines_drawn_by_two_programs_leave_no_buffer_behind",)),
    Mutant("soak: the overlays' mesh looked up before the objects evict it", "shadeview/gpu/renderer.py",
           (("        with self.current():\n            framebuffer.use()\n            self.ctx.viewport = viewport\n"
             "            if wireframe:",
             "        with self.current():\n            gpu = self.gpu_mesh(scene.merged_mesh)\n            framebuffer.use()\n"
             "            self.ctx.viewport = viewport\n            if wireframe:"),
            ("            gpu = self._resources.mesh(scene.merged_mesh, len(scene.objects) + 1)\n", "")),
           tests=("tests/test_soak.py::test_overlays_on_a_scene_of_more_objects_than_the_mesh_cache_leave_no_buffer_behind",)),
    # Required extensions (the gallery, issue 30 item 8): a required layer is drawn without, an unknown one refused.
    Mutant("a required unknown extension accepted", "shadeview/io/loaders/gltf/extensions.py",
           (('        if status == "unknown":', '        if status == "never":'),),
           tests=("tests/test_gltf_reader.py::test_extensions_required_are_refused_unless_known_and_ignored_ones_warn_once",)),
    Mutant("a required ignored extension warned of twice", "shadeview/io/loaders/gltf/extensions.py",
           (("!= \"implemented\"} - set(asked))", "!= \"implemented\"})"),),
           tests=("tests/test_gltf_reader.py::test_extensions_required_are_refused_unless_known_and_ignored_ones_warn_once",)),
    # explain's texels (issue 30, item 2): the panel reads the material pictures where each model reads them.
    Mutant("explain's occlusion left off the ambient term", "shadeview/lesson/explain.py",
           (("        amb_d, amb_s = amb_d * occlusion, amb_s * occlusion", "        pass"),),
           tests=("tests/test_explain_texels.py",)),
    Mutant("explain's Gouraud reads the pictures at the point, not each corner", "shadeview/lesson/texels.py",
           (('"gouraud": np.eye(3)', '"gouraud": np.tile(point.barycentric, (3, 1))'),),
           tests=("tests/test_explain_texels.py",)),
    # The classic mapping per texel (issue 30, item 2): glTF's pictures under phong and blinn.
    Mutant("the classic mapping's ks per texel without the metal's base colour", "shaders/brdf_pars.glsl",
           (("    classic_ks = vec3(0.04 * (1.0 - m)) + u_base_color * m;", "    classic_ks = vec3(0.04 * (1.0 - m)) + m;"),),
           tests=("tests/test_classic_texels.py",)),
    Mutant("the classic mapping's occlusion picture ignored", "shaders/illumination_pars.glsl",
           (("    D += u_ambient * classic_occlusion;", "    D += u_ambient;"),),
           tests=("tests/test_classic_texels.py",)),
    Mutant("glTF's pictures read under pbr alone", "shadeview/gpu/variants.py",
           (("    maps = obj.material_maps if illumination == 2 or classic else None",
             "    maps = obj.material_maps if illumination == 2 else None"),),
           tests=("tests/test_classic_texels.py",)),
    # --- layers: glTF's material layers under pbr, KHR_materials_sheen and _clearcoat (tests/test_material_layers.py) ---
    Mutant("sheen's albedo scaling of the base dropped", "shaders/brdf_pars.glsl",
           (("sheen_max3() * max(sheen_E(nv), sheen_E(nl)), 0.0);", "sheen_max3() * max(sheen_E(nv), sheen_E(nl)), 1.0);"),),
           tests=(LAYERS + "::test_the_sheen_term_is_the_extensions",)),
    Mutant("sheen's scaling reads N·V alone", "shaders/brdf_pars.glsl",
           (("max(sheen_E(nv), sheen_E(nl))", "sheen_E(nv)"),),
           tests=(LAYERS + "::test_the_sheen_term_is_the_extensions",)),
    Mutant("sheen's alpha the roughness, not its square", "shaders/brdf_pars.glsl",
           (("float alpha = max(u_sheen_roughness * u_sheen_roughness, ALPHA_MIN);",
             "float alpha = max(u_sheen_roughness, ALPHA_MIN);"),),
           tests=(LAYERS + "::test_the_sheen_term_is_the_extensions",)),
    Mutant("sheen's visibility without its Lambda(N.L)", "shaders/brdf_pars.glsl",
           ((" + sheen_lambda(min(nl, 1.0), alpha))", ")"),),
           tests=(LAYERS + "::test_the_sheen_term_is_the_extensions",)),
    Mutant("sheen's ambient leaves the base unscaled", "shaders/brdf_pars.glsl",
           (("    Ia *= max(1.0 - sheen_max3() * e, 0.0);\n", ""),),
           tests=(LAYERS + "::test_a_sheen_sphere_matches_the_float64_reference",)),
    Mutant("sheen's albedo row read at the base's roughness", "shadeview/gpu/uniforms.py",
           (('"u_sheen_row": sheen_albedo.row(float(m.sheen_roughness))',
             '"u_sheen_row": sheen_albedo.row(float(m.roughness))'),),
           tests=(LAYERS + "::test_a_sheen_sphere_matches_the_float64_reference",)),
    Mutant("the sheen table integrated with alpha = roughness", "shadeview/core/sheen_albedo.py",
           (("    return np.maximum(np.asarray(roughness, float) ** 2, ALPHA_MIN)",
             "    return np.maximum(np.asarray(roughness, float), ALPHA_MIN)"),),
           tests=(LAYERS + "::test_the_sheen_table_is_its_integration",)),
    Mutant("the key drops the sheen", "shadeview/gpu/variants.py",
           (("        sheen=illumination == 2 and has_sheen(m),", "        sheen=False,"),),
           tests=(LAYERS + "::test_a_sheen_changes_the_picture_and_none_is_the_base_byte_for_byte",)),
    Mutant("a sheen key passes under phong in silence", "shadeview/model/materials.py",
           (('"thickness", "sheen_color", "sheen_roughness",', '"thickness", "sheen_roughness",'),),
           tests=(LAYERS + "::test_a_scene_file_sets_the_sheen_of_a_pbr_material_and_nothing_else",)),
    Mutant("the glTF loader reads no sheen", "shadeview/io/loaders/gltf/materials.py",
           (("        keys.update(sheen_keys(extensions, self._layer_picture))\n", ""),),
           tests=(LAYERS + "::test_a_gltf_sheen_is_read_with_its_pictures_means_and_matches_the_reference",)),
    Mutant("the sheen colour picture's mean not sRGB-decoded", "shadeview/io/loaders/gltf/layers.py",
           (("color = color * decode(picture).reshape(-1, 3).mean(axis=0)",
             "color = color * picture.reshape(-1, 3).mean(axis=0)"),),
           tests=(LAYERS + "::test_a_gltf_sheen_is_read_with_its_pictures_means_and_matches_the_reference",)),
    Mutant("explain's pbr terms without the sheen's lobe", "shadeview/lesson/illumination.py",
           (("    if has_sheen(material):  # KHR_materials_sheen: the base scaled",
             "    if False:  # KHR_materials_sheen: the base scaled"),),
           tests=(LAYERS + "::test_explains_sum_with_a_sheen_is_the_rendered_pixel",)),
    Mutant("clearcoat: the base not dimmed under the coat", "shaders/brdf_pars.glsl",
           (("    return E * (1.0 - w);", "    return E;"),),
           tests=(LAYERS + "::test_the_clearcoat_term_is_the_extensions",)),
    Mutant("clearcoat's Fresnel at N.V with f0 0.4", "shaders/brdf_pars.glsl",
           (("u_clearcoat * (0.04 + 0.96 * (u2 * u2 * u))", "u_clearcoat * (0.4 + 0.6 * (u2 * u2 * u))"),),
           tests=(LAYERS + "::test_the_clearcoat_term_is_the_extensions",)),
    Mutant("clearcoat's alpha the roughness, not its square", "shaders/brdf_pars.glsl",
           (("float alpha = max(u_clearcoat_roughness * u_clearcoat_roughness, ALPHA_MIN);",
             "float alpha = max(u_clearcoat_roughness, ALPHA_MIN);"),),
           tests=(LAYERS + "::test_the_clearcoat_term_is_the_extensions",)),
    Mutant("clearcoat's ambient leaves what lies beneath undimmed", "shaders/brdf_pars.glsl",
           (("    Ia *= 1.0 - w;\n", ""),),
           tests=(LAYERS + "::test_a_clear_coated_sphere_matches_the_float64_reference",)),
    Mutant("clearcoat's ambient albedo at the base's roughness", "shadeview/gpu/uniforms.py",
           (("                row = brdf_row(float(m.clearcoat_roughness))",
             "                row = brdf_row(float(m.roughness))"),),
           tests=(LAYERS + "::test_a_clear_coated_sphere_matches_the_float64_reference",)),
    Mutant("the key drops the clear coat", "shadeview/gpu/variants.py",
           (("        clearcoat=illumination == 2 and has_clearcoat(m),", "        clearcoat=False,"),),
           tests=(LAYERS + "::test_a_coat_changes_the_picture_and_none_is_the_base_byte_for_byte",)),
    Mutant("the glTF clear coat's roughness picture read in red", "shadeview/io/loaders/gltf/layers.py",
           (("        rough *= float(picture[..., 1].mean())", "        rough *= float(picture[..., 0].mean())"),),
           tests=(LAYERS + "::test_a_gltf_clearcoat_is_read_with_its_pictures_means_and_matches_the_reference",)),
    Mutant("explain's pbr terms without the clear coat", "shadeview/lesson/illumination.py",
           (("    if has_clearcoat(material):  # KHR_materials_clearcoat: what lies beneath",
             "    if False:  # KHR_materials_clearcoat: what lies beneath"),),
           tests=(LAYERS + "::test_explains_sum_with_a_coat_is_the_rendered_pixel",)),
)

def _copy_package(dest: Path) -> Path:
    pkg = dest / "shadeview"
    shutil.copytree(ROOT / "shadeview", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "shaders", pkg / "shaders", ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def _target(copy: Path, rel: str) -> Path:
    head, _, rest = rel.partition("/")
    return copy / "shadeview" / ("shaders" if head == "shaders" else "") / rest


def _apply(copy: Path, rel: str, edits) -> None:
    path = _target(copy, rel)
    text = path.read_text()
    for old, new in edits:
        count = text.count(old)
        if count != 1:
            raise SystemExit(f"mutation.py: {rel}: {old!r} occurs {count} times, not once; update the mutant")
        text = text.replace(old, new)
    if path.suffix == ".py":
        # A mutant that is not Python any more fails every import: "caught", but by no test's assertion.
        try:
            compile(text, str(path), "exec")
        except SyntaxError as exc:
            raise SystemExit(f"mutation.py: {rel}: the mutant does not compile ({exc.msg}, line {exc.lineno}); "
                             "plant a bug that runs") from None
    path.write_text(text)


def _run_tests(copy: Path, tests, log: Path) -> tuple[bool, str]:
    env = {**os.environ, "PYTHONPATH": str(copy), "PYTHONDONTWRITEBYTECODE": "1"}
    # -P: python -m would put the working folder, with the real package in it, before PYTHONPATH.
    # No xdist: two mutants already run side by side, one per core.
    cmd = [sys.executable, "-P", "-m", "pytest", "-x", "-q", "-p", "no:xdist", "-W", "ignore", "-rf",
           "--backends", "egl", "--expect-package", str(copy / "shadeview"), "--basetemp", str(copy / "pytest-tmp"),
           *tests]
    r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    log.write_text(r.stdout + r.stderr)
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", r.stdout, re.M)
    if r.returncode == 0:
        return True, ""
    return False, failed[0] if failed else f"pytest exit {r.returncode}"


def _reason(log: Path) -> str:
    """The first assertion line of a failed run, so a kill by an unrelated error is seen."""
    lines = [line[1:].strip() for line in log.read_text().splitlines() if line.startswith("E ")]
    return lines[0][:160] if lines else ""


def _trial(mutant: Mutant, workdir: Path) -> dict:
    copy = _copy_package(Path(tempfile.mkdtemp(dir=workdir)))
    _apply(copy, mutant.path, mutant.edits)
    for rel, edits in mutant.also:
        _apply(copy, rel, edits)
    start = time.monotonic()
    passed, caught_by = _run_tests(copy, mutant.tests, copy / "pytest.log")
    return {"mutant": mutant, "survived": passed, "caught_by": caught_by, "seconds": time.monotonic() - start,
            "log": copy / "pytest.log"}


def markdown(results) -> str:
    rows = ["| planted bug | where | caught by |", "|---|---|---|"]
    for r in results:
        m = r["mutant"]
        where = ", ".join([m.path.split("/")[-1], *(rel.split("/")[-1] for rel, _ in m.also)])
        caught = "**survived**" if r["survived"] else f"`{r['caught_by'].replace('tests/', '')}`"
        rows.append(f"| {m.name} | `{where}` | {caught} |")
    return "\n".join(rows)


def changed_files(base: str = "main") -> set[str]:
    """Files (relative to the repository) that differ from the merge-base of HEAD with ``base``: committed on
    this branch, changed in the working tree or the index, or untracked."""
    git = lambda *a: subprocess.run(["git", *a], cwd=ROOT, capture_output=True, text=True)  # noqa: E731
    for ref in (base, f"origin/{base}"):
        r = git("merge-base", "HEAD", ref)
        if r.returncode == 0:
            break
    else:
        raise SystemExit(f"mutation.py --changed: no branch {base} or origin/{base} to compare with")
    diff = git("diff", "--name-only", r.stdout.strip())  # against the working tree: uncommitted edits too
    untracked = git("ls-files", "--others", "--exclude-standard")
    return set(diff.stdout.split()) | set(untracked.stdout.split())


def files_of(m: Mutant) -> set[str]:
    return {m.path, *(rel for rel, _ in m.also)}


def check_edits(mutants) -> None:
    """Every mutant's edits apply to a fresh copy, each old text found exactly once, and a mutated Python file still
    compiles (SystemExit otherwise)."""
    with tempfile.TemporaryDirectory(prefix="shadeview-mutants-") as tmp:
        for m in mutants:
            probe = _copy_package(Path(tempfile.mkdtemp(dir=tmp)))
            _apply(probe, m.path, m.edits)
            for rel, edits in m.also:
                _apply(probe, rel, edits)
            shutil.rmtree(probe)


def main(argv) -> int:
    table = "--table" in argv
    wanted = [a for a in argv[1:] if not a.startswith("--")]
    mutants = [m for m in MUTANTS if not wanted or any(w in m.name for w in wanted)]
    if "--check" in argv:
        check_edits(mutants)
        print(f"mutation.py: the edits of {len(mutants)} mutants each apply exactly once")
        return 0
    if "--changed" in argv:
        changed = changed_files()
        # A mutant's own test files count too: a weakened test must still catch its bugs.
        mutants = [m for m in mutants if (files_of(m) | {t.split("::")[0] for t in m.tests}) & changed]
        if not mutants:
            print("mutation.py: no mutant's file differs from main; nothing to run")
            return 0
        print(f"mutation.py: {len(mutants)} mutants in the files changed since main", flush=True)
    check_edits(mutants)  # every edit applies before time goes on any run
    with tempfile.TemporaryDirectory(prefix="shadeview-mutants-") as tmp:
        work = Path(tmp)
        start = time.monotonic()
        baseline_tests = sorted({t for m in mutants for t in m.tests})
        clean = _copy_package(Path(tempfile.mkdtemp(dir=work)))
        ok, caught = _run_tests(clean, baseline_tests, clean / "pytest.log")
        if not ok:
            print((clean / "pytest.log").read_text()[-3000:], file=sys.stderr)
            print(f"mutation.py: the unmutated copy fails its tests ({caught}); fix the suite first", file=sys.stderr)
            return 1
        print(f"mutation.py: unmutated copy passes {len(baseline_tests)} test files "
              f"({time.monotonic() - start:.0f} s)", flush=True)
        with ThreadPoolExecutor(max_workers=max(1, min(2, os.cpu_count() or 1))) as pool:
            results = []
            for r in pool.map(lambda m: _trial(m, work), mutants):
                verdict = "SURVIVED" if r["survived"] else f"caught by {r['caught_by']}: {_reason(r['log'])}"
                print(f"  {r['mutant'].name}: {verdict} ({r['seconds']:.0f} s)", flush=True)
                if r["survived"]:
                    print("    " + r["log"].read_text()[-400:].replace("\n", "\n    "), flush=True)
                results.append(r)
        survivors = [r for r in results if r["survived"]]
        print(f"mutation.py: {len(results) - len(survivors)} of {len(results)} mutants caught "
              f"in {time.monotonic() - start:.0f} s")
        if table:
            print(markdown(results))
        return 1 if survivors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
