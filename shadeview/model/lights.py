"""Lights: ambient, directional, point and spot, their field tables and checks, sorted by type, and the
default pair a scene gets. Pure Python and numpy; no GL.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from shadeview.core.errors import SceneError
from shadeview.model import schema as S
from shadeview.model.materials import RGB
from shadeview.model.settings import Camera

LIGHT_TYPES = ("ambient", "directional", "point", "spot")
# A scene's lights, of every type: counted before each is checked (about 90 µs a light, 9 s for 100,000), since
# no program holds that many (16,384 directional lights take 131,072 uniform components; llvmpipe holds 16,384,
# 2,016 lights: the GL's own bound is shadeview/gpu/limits.py's, checked before any compile).
MAX_LIGHTS = 16_384


@dataclass(frozen=True)
class AmbientLight:
    intensity: RGB = (0.3, 0.3, 0.3)
    type: str = field(default="ambient", init=False)


@dataclass(frozen=True)
class DirectionalLight:
    direction: tuple[float, float, float] = (-1.0, -1.0, -1.0)  # the way the light travels
    intensity: RGB = (1.0, 1.0, 1.0)
    shadows: bool = False  # cast shadows: a point this light cannot see gets neither its diffuse nor its specular term
    type: str = field(default="directional", init=False)


@dataclass(frozen=True)
class PointLight:
    position: tuple[float, float, float] = (3.0, 3.0, 5.0)
    intensity: RGB = (1.0, 1.0, 1.0)
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)  # f_att = 1/(c + l d + q d²)
    shadows: bool = False
    # glTF's range window (KHR_lights_punctual): f_att times clamp(1 − (d/range)⁴, 0, 1), 0 from d = range on;
    # None: no window, the classic model's f_att alone.
    range: float | None = None
    type: str = field(default="point", init=False)


@dataclass(frozen=True)
class SpotLight:
    position: tuple[float, float, float] = (0.0, 4.0, 0.0)
    direction: tuple[float, float, float] = (0.0, -1.0, 0.0)
    intensity: RGB = (1.0, 1.0, 1.0)
    cutoff: float = 30.0  # half-angle of the cone, degrees
    inner: float | None = None  # None: equal to cutoff, a hard edge
    exponent: float = 0.0
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)
    shadows: bool = False
    range: float | None = None  # as a point light's
    # The edge between inner and cutoff: "smoothstep" of cos γ (the classic spot), or "gltf", KHR_lights_punctual's
    # t², t = clamp((cos γ − cos cutoff) / max(0.001, cos inner − cos cutoff), 0, 1), which falls off faster.
    falloff: str = "smoothstep"
    type: str = field(default="spot", init=False)

    @property
    def inner_deg(self) -> float:
        return self.cutoff if self.inner is None else self.inner


Light = AmbientLight | DirectionalLight | PointLight | SpotLight


class LightsByType(NamedTuple):
    """A scene's lights sorted by type, in their order: the one place that does it (the variant
    key, the uniforms, the viewer's selection and the command line all read this)."""

    ambient: tuple
    directional: tuple
    point: tuple
    spot: tuple

    @property
    def direct(self) -> tuple:
        """The lights that have a direction at a point, in the order the shaders loop over them."""
        return self.directional + self.point + self.spot


def lights_by_type(lights) -> LightsByType:
    return LightsByType(*(tuple(light for light in lights if light.type == kind) for kind in LIGHT_TYPES))


def default_lights(mesh, camera: Camera) -> tuple[Light, ...]:
    """Ambient plus a white point light above and to the right of the eye (``mesh``: a Mesh or Bounds)."""
    eye = np.asarray(camera.eye)
    offset = np.array([0.5, 0.5, 0.0]) * mesh.radius
    return (AmbientLight(), PointLight(position=tuple(eye + offset)))



_ATTENUATION = S.vec3()
_RANGE = S.optional(S.number(0.0, lo_open=True))
SPOT_FALLOFFS = ("smoothstep", "gltf")
_LIGHT_FIELDS = {
    "ambient": {"intensity": (S.rgb(), S.REQUIRED)},
    "directional": {"direction": (S.vec3(nonzero=True), S.REQUIRED), "intensity": (S.rgb(), S.REQUIRED),
                    "shadows": (S.boolean, False)},
    "point": {
        "position": (S.vec3(position=True), S.REQUIRED),
        "intensity": (S.rgb(), S.REQUIRED),
        "attenuation": (_ATTENUATION, (1.0, 0.0, 0.0)),
        "shadows": (S.boolean, False),
        "range": (_RANGE, None),
    },
    "spot": {
        "position": (S.vec3(position=True), S.REQUIRED),
        "direction": (S.vec3(nonzero=True), S.REQUIRED),
        "intensity": (S.rgb(), S.REQUIRED),
        "cutoff": (S.number(0.0, 180.0), S.REQUIRED),
        "inner": (S.number(0.0, 180.0), None),
        "exponent": (S.number(0.0), 0.0),
        "attenuation": (_ATTENUATION, (1.0, 0.0, 0.0)),
        "shadows": (S.boolean, False),
        "range": (_RANGE, None),
        "falloff": (S.choice(*SPOT_FALLOFFS), "smoothstep"),
    },
}
_LIGHT_CLASSES = {"ambient": AmbientLight, "directional": DirectionalLight, "point": PointLight, "spot": SpotLight}
def light_from_table(item, path: str) -> Light:
    """A light from its table of keys (``type`` and its fields), checked: the rule for files and Python alike."""
    if not isinstance(item, dict):
        raise S.Invalid(path, "expected a table")
    if "type" not in item:
        raise S.Invalid(f"{path}.type", f"missing required key; one of {', '.join(LIGHT_TYPES)}")
    kind = S.choice(*LIGHT_TYPES)(item["type"], f"{path}.type")
    fields = {"type": (S.string, S.REQUIRED), **_LIGHT_FIELDS[kind]}
    t = S.check_table(item, fields, path)
    del t["type"]
    if "attenuation" in t:
        att = t["attenuation"]
        if min(att) < 0:
            raise S.Invalid(f"{path}.attenuation", f"terms must be >= 0, got {list(att)}")
        if not any(att):
            raise S.Invalid(f"{path}.attenuation", "all three terms are zero: the light would be infinitely bright")
    if kind == "spot" and t["inner"] is not None and t["inner"] > t["cutoff"]:
        raise S.Invalid(f"{path}.inner", f"must not exceed cutoff ({t['cutoff']:g}), got {t['inner']:g}")
    return _LIGHT_CLASSES[kind](**t)


def check_light_count(lights, source: str = "<scene>") -> None:
    """Refuse more than MAX_LIGHTS lights in one line, before any of them is checked."""
    n = len(lights)
    if n > MAX_LIGHTS:
        raise SceneError(f"{source}: {n:,} lights, more than the {MAX_LIGHTS:,} a scene may have (MAX_LIGHTS; the "
                         "GL's own limit, checked before any compile, is lower)")


def validate_lights(lights, source: str = "<scene>") -> tuple[Light, ...]:
    """Check lights built in Python with the same rules as a scene file's."""
    check_light_count(lights, source)
    out = []
    for i, light in enumerate(lights):
        if not isinstance(light, (AmbientLight, DirectionalLight, PointLight, SpotLight)):
            raise SceneError(f"{source}: lights[{i}]: expected a light object, got {type(light).__name__}")
        data = {k: v for k, v in dataclasses.asdict(light).items() if v is not None}
        try:
            out.append(light_from_table(data, f"lights[{i}]"))
        except S.Invalid as exc:
            raise S.scene_error(source, exc) from None
    return tuple(out)
