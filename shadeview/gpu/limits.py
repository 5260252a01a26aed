"""What one lit program can hold, checked before a compiler sees it (docs/internals.md, "Limits").

A lit variant's light uniforms are arrays of one element per light of a type (``shaders/lights_pars.glsl``,
``shaders/shadows_pars.glsl``), and a GL holds only so many uniform components in one stage. Past them the
program is compiled and then the linker refuses in its own words ("Too many fragment shader default uniform
block components", 0.5 s for 5,000 lights on llvmpipe; "uniform locations 200005 > 81920" after 10 s for
100,000, 9 of them spent checking each light). So the components a scene's lights take are counted here from the
variant's key, and a scene that needs more than the context holds is refused in one line naming the limit,
before any program is compiled (a scene's count is first held to model.lights.MAX_LIGHTS, before each light is
checked). The shadow bitmasks (``DIR_SHADOWS``, ...) are GLSL int literals with a bit per
light of the type, by its index: a shadow-casting light past bit 30 would make a literal no compiler takes
(33 lights: "literal value 8589934591 out of range"), so it is refused as well. No GL calls: the context's
limits come from its info, read once.
"""

from __future__ import annotations

import dataclasses
import math

from shadeview.core.errors import ShadeviewError
from shadeview.gpu import variants
from shadeview.model.scene import Scene, lights_by_type

# Per type: only the first this many lights of a type may cast shadows (the shader's mask of them is one
# positive 32-bit GLSL int, bit i for the type's light i).
MAX_SHADOW_LIGHTS = 31
# Uniform components kept for all but the light arrays: matrices, material, offsets, the mask pass's
# choices (64 vec4; a variant with shadows of every type takes 40, tests/test_limits.py, and a texture, a map
# or an alpha mode adds a vec4 or two).
RESERVED_COMPONENTS = 256
# Where the context does not say: GL 3.3's least GL_MAX_{VERTEX,FRAGMENT}_UNIFORM_COMPONENTS.
FALLBACK_UNIFORM_COMPONENTS = 1024
SLOT = 4  # components one array element is counted as: a vec4 slot, however few it uses (a GL may pack tighter)
STAGE_LIMITS = ("GL_MAX_VERTEX_UNIFORM_COMPONENTS", "GL_MAX_FRAGMENT_UNIFORM_COMPONENTS")
LABELS = {"dir": "directional", "point": "point", "spot": "spot"}


def light_arrays(key: variants.VariantKey) -> dict[str, tuple[int, int]]:
    """The light and shadow uniform arrays a lit variant's program declares: {name: (elements, vec4 slots an
    element)}, by the same #if's as the GLSL (flat and Gouraud evaluate them per vertex, Phong per pixel)."""
    att = key.att_constant or key.att_linear or key.att_quadratic
    shadows = key.shadow_views > 0
    rows = {
        "dir": (key.num_dir, {"u_dir_L": True, "u_dir_I": True, "u_dir_shadow_view": shadows and key.dir_shadows}),
        "point": (key.num_point, {"u_point_pos": True, "u_point_I": True, "u_point_att": att,
                                  "u_point_shadow_view": shadows and key.point_shadows}),
        "spot": (key.num_spot, {"u_spot_pos": True, "u_spot_dir": True, "u_spot_I": True, "u_spot_cos_cutoff": True,
                                "u_spot_cos_inner": key.spot_smooth, "u_spot_exponent": key.spot_exponent,
                                "u_spot_att": att, "u_spot_shadow_view": shadows and key.spot_shadows,
                                "u_spot_shadow_faces": shadows and key.spot_shadows}),
    }
    out = {name: (n, 1) for n, arrays in rows.values() if n for name, on in arrays.items() if on}
    if shadows:  # one view of a shadow map: a mat4 (4 slots), a plane, a tile and a texel's size
        out.update(u_shadow_mvp=(key.shadow_views, 4), u_shadow_plane=(key.shadow_views, 1),
                   u_shadow_tile=(key.shadow_views, 1), u_shadow_texel=(key.shadow_views, 1))
    return out


def light_components(key: variants.VariantKey) -> int:
    """The uniform components the key's light and shadow arrays take, each element counted as whole slots."""
    return sum(n * slots * SLOT for n, slots in light_arrays(key).values())


def layer_components(key: variants.VariantKey) -> int:
    """The material layers' rows (brdf_pars.glsl): KHR_materials_sheen's E and the clear coat's albedo, a float at
    each of the table's 32 N·V nodes, each element counted as a whole slot; beyond the reserve, which they would
    otherwise eat into."""
    rows = int(getattr(key, "sheen", False)) + int(getattr(key, "clearcoat", False) and key.ambient)
    return rows * 32 * SLOT


def uniform_limit(info: dict) -> tuple[int, str]:
    """(components, the limit's name): the smaller of the two stages' limits, since flat and Gouraud shading
    evaluate the lights in the vertex stage and Phong in the fragment stage; the fallback where neither is said."""
    said = [(int(info[n]), n) for n in STAGE_LIMITS if isinstance(info.get(n), int) and info[n] > 0]
    return min(said) if said else (FALLBACK_UNIFORM_COMPONENTS, "FALLBACK_UNIFORM_COMPONENTS, GL 3.3's least")


def check_shadow_masks(scene: Scene) -> None:
    """Refuse a shadow-casting light past its type's bitmask, in one line naming it and the limit."""
    by = lights_by_type(scene.lights)
    for kind, lights in (("dir", by.directional), ("point", by.point), ("spot", by.spot)):
        for i in range(MAX_SHADOW_LIGHTS, len(lights)):
            if lights[i].shadows:
                label = LABELS[kind]
                raise ShadeviewError(f"{label} light {i + 1} of {len(lights):,} casts shadows, but only the first "
                                     f"{MAX_SHADOW_LIGHTS} {label} lights may (MAX_SHADOW_LIGHTS: the shader holds "
                                     "a type's shadow casters as the bits of one int); list it among them, or "
                                     "set shadows = false")


def lit_key(scene: Scene) -> variants.VariantKey | None:
    """The lit variant of the scene's first object that is lit (its light arrays are every lit object's), or None."""
    obj = next((o for o in scene.objects if not scene.material_of(o).unlit), None)
    return None if obj is None else variants.key_for(scene, "phong", obj=obj)


def check_lights(scene: Scene, limit: tuple[int, str]) -> None:
    """Refuse, in one line naming the limit, a scene whose lights one program cannot hold: a shadow caster past
    its type's bitmask, or light arrays past the GL's uniform components (``limit``, from ``uniform_limit``)."""
    check_shadow_masks(scene)
    key = lit_key(scene)
    if key is None:
        return
    have, name = limit
    need = light_components(key) + layer_components(key) + RESERVED_COMPONENTS
    counts = {"dir": key.num_dir, "point": key.num_point, "spot": key.num_spot}
    if need <= have or not any(counts.values()):  # without lights, the reserve is the GL's to judge
        return
    # The type whose lights take the most, and how many of it would fit beside the others as they are.
    each = {k: light_components(key) - light_components(dataclasses.replace(key, **{f"num_{k}": n - 1}))
            for k, n in counts.items() if n}
    worst = max(each, key=lambda k: counts[k] * each[k])
    fit = max(0, counts[worst] - math.ceil((need - have) / each[worst]))
    listed = ", ".join(f"{n:,} {LABELS[k]}" for k, n in counts.items() if n)
    raise ShadeviewError(f"the scene's lights ({listed}) need {need:,} uniform components in one program, more "
                         f"than the {have:,} this GL holds ({name}): at most {fit:,} {LABELS[worst]} lights fit "
                         f"beside the rest, {each[worst]} components each")


class LightLimit:
    """``check_lights`` against one context's limit, remembering the last lights and objects it passed: another
    frame of the same scene costs two identity tests."""

    def __init__(self, info: dict):
        self.limit = uniform_limit(info)
        self._passed: tuple = (None, None)

    def check(self, scene: Scene) -> None:
        if scene.lights is self._passed[0] and scene.objects is self._passed[1]:
            return
        check_lights(scene, self.limit)
        self._passed = (scene.lights, scene.objects)
