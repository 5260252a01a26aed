"""What a scene is drawn with: its camera (with the default one that frames the scene) and its render
settings, their field tables and checks. Pure Python and numpy; no GL.
"""

from __future__ import annotations

import math
import numbers

from dataclasses import dataclass

import numpy as np

from shadeview.core.errors import ShadeviewError
from shadeview.geometry.vectors import unit, usable
from shadeview.model import schema as S
from shadeview.model import shading_models
from shadeview.model.camera import frame_sphere
from shadeview.model.materials import RGB

TONE_MAPS = ("none", "khronos_neutral")
MAX_SIZE = 65536  # a sanity bound; the renderer checks the context's own, smaller limit
# A three-quarter view from +Z, 35° to the right and 30° above: no axis-aligned face is seen edge-on (the
# cube's three visible faces have N·V of at least 0.24 at every aspect, tests/test_camera.py), and the three
# are not the isometric view's equal thirds (45°, 35.3°), so each reads as its own shade. The view before
# issue 27, (0.35, 0.25, 1.0), saw a cube's top face at N·V 0.015; the goldens keep it (tests/golden_cases.py).
DEFAULT_VIEW = (math.sin(math.radians(35)) * math.cos(math.radians(30)), math.sin(math.radians(30)),
                math.cos(math.radians(35)) * math.cos(math.radians(30)))


@dataclass(frozen=True)
class Camera:
    eye: tuple[float, float, float] = (0.0, 0.0, 4.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = 45.0  # vertical, degrees
    near: float | None = None  # None: fitted to the mesh's bounds
    far: float | None = None
    # The half height of an orthographic view (glTF's ymag), the width the frame's aspect times it; None:
    # a perspective view of ``fov``. It wins over a front end's perspective/orthographic toggle.
    ortho_half_height: float | None = None
    # True for the default camera: the eye's distance is re-fitted for each frame's
    # aspect, so a narrow panel or a --size override still shows the whole mesh.
    framing: bool = False


@dataclass(frozen=True)
class RenderSettings:
    shading: str = "phong"
    width: int = 512
    height: int = 512
    background: RGB = (0.0, 0.0, 0.0)
    # Colour management (README: "Colour management"): True decodes sRGB-coded inputs and encodes the
    # output; False takes every value as stored and writes the output as computed; None (the default):
    # True when an object comes from a format that defines it (glTF), else False. ``Scene.srgb`` resolves it.
    srgb: bool | None = None
    two_sided: bool = True  # a back face is lit with its normal negated, not left dark
    # MSAA samples of the colour picture (1, 2, 4 or 8); None: the GL's default (Renderer.samples_for):
    # 1 on a software rasterizer, where every sample costs, 4 on a GPU. The buffers stay single-sample.
    samples: int | None = None
    # Applied to every lit fragment before the one clamp, in this order (README "Exposure and tone mapping"): a
    # scale, then a tone map, "none" or "khronos_neutral" (Khronos PBR Neutral, the glTF sample viewer's default),
    # which brings the physical units of a glTF file's lights into [0, 1]. 1 and "none" compile to nothing.
    exposure: float = 1.0
    tone_map: str = "none"


def default_camera(mesh, render: RenderSettings = RenderSettings(), fov: float = 45.0,
                   view=DEFAULT_VIEW) -> Camera:
    """A camera that frames the bounding sphere of ``mesh`` (a Mesh or Bounds) from ``view``, a direction
    from its centre toward the eye."""
    eye = frame_sphere(mesh.center, mesh.radius, fov, render.width / render.height, view)
    return Camera(eye=tuple(eye), target=tuple(mesh.center), up=(0.0, 1.0, 0.0), fov=fov, framing=True)



CAMERA_FIELDS = {
    "eye": (S.vec3(position=True), None),
    "target": (S.vec3(position=True), None),
    "up": (S.vec3(nonzero=True), Camera.up),
    "fov": (S.number(0.0, 180.0, lo_open=True, hi_open=True), Camera.fov),
    "near": (S.number(0.0, lo_open=True), None),
    "far": (S.number(0.0, lo_open=True), None),
    "ortho_half_height": (S.number(0.0, lo_open=True), None),
}
RENDER_FIELDS = {
    "shading": (S.choice(*shading_models.NAMES), RenderSettings.shading),
    "width": (S.integer(1, MAX_SIZE), RenderSettings.width),
    "height": (S.integer(1, MAX_SIZE), RenderSettings.height),
    "background": (S.rgb(), RenderSettings.background),
    "srgb": (S.optional(S.boolean), RenderSettings.srgb),
    "two_sided": (S.boolean, RenderSettings.two_sided),
    "samples": (S.optional(S.integer_of(1, 2, 4, 8)), RenderSettings.samples),
    "exposure": (S.number(0.0, lo_open=True), RenderSettings.exposure),
    "tone_map": (S.choice(*TONE_MAPS), RenderSettings.tone_map),
}


def check_size(size, what: str = "size") -> tuple[int, int]:
    """``size`` as (width, height) ints, or one ShadeviewError line: the rule of the command line's ``--size``
    (two whole numbers of pixels, each at least 1), for every front end that takes a frame size (a notebook's
    ``view``, the page's server and its sessions), checked before any GL work. The upper bound is the GL's own
    (``Renderer.max_size``), which only a context can say."""
    try:
        w, h = size
    except (TypeError, ValueError):
        raise ShadeviewError(f"{what} must be (width, height) in pixels, got {size!r}") from None
    if not all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in (w, h)):
        raise ShadeviewError(f"{what} must be (width, height), two whole numbers of pixels, got {size!r}")
    if w < 1 or h < 1:
        raise ShadeviewError(f"{what} {w}x{h}: width and height must be positive (at least 1 pixel)")
    return int(w), int(h)


def check_camera(camera: Camera) -> None:
    """What a camera needs beyond its fields' types: a view direction, an up, ordered planes."""
    view = np.subtract(camera.target, camera.eye)
    if not usable(view):
        raise S.Invalid("camera.eye", "the eye and the target are the same point")
    if not usable(np.cross(unit(view), unit(camera.up))) or \
            np.linalg.norm(np.cross(unit(view), unit(camera.up))) <= 1e-9:
        raise S.Invalid("camera.up", "is parallel to the view direction")
    if camera.near is not None and camera.far is not None and not camera.near < camera.far:
        raise S.Invalid("camera.near", f"must be less than far ({camera.far:g})")
