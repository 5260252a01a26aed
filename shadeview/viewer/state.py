"""What the viewer shows, as plain Python: no GL, no window.

Keys arrive as names ("G", "TAB", "+") and turn into method calls through the
binding table; ``scene()`` derives the Scene the renderer draws.

Lights are kept in the frame they live in: in the world, or, when they follow
the camera (the headlight of a bare mesh file), in camera coordinates relative
to the eye, so orbiting carries them round with the eye.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
import pyrr

from shadeview.core.errors import ShadeviewError
from shadeview.io import overrides
from shadeview.model.scene import Scene, default_lights
from shadeview.model import shading_models
from shadeview.model.materials import ILLUMINATIONS
from shadeview.viewer import bindings, params
from shadeview.viewer.orbit import OrbitCamera, arcball_rotation
from shadeview.viewer.views import PRESETS

MESSAGE_S = 6.0  # how long a notice stays on screen
ERROR_S = 20.0  # an error stays longer: it is read, not glanced at
SAMPLE_COUNTS = (1, 2, 4, 8)  # U's MSAA counts, those past the GL's own left out
BACKGROUNDS = (None, (0.18, 0.18, 0.2), (1.0, 1.0, 1.0))  # None: the scene's own
TERM_VIEWS = ("the picture", "the ambient term", "the diffuse term", "the specular term", "the emission",
              "the sum of the terms")
BACKGROUND_NAMES = ("the scene's background", "dark grey background", "white background")


def is_default_scene(scene: Scene) -> bool:
    """A bare mesh file's scene: its lights are the default pair placed by its camera."""
    return scene.lights == default_lights(scene.bounds, scene.camera)


@dataclass
class ViewerState:
    base: Scene
    shading: str = "phong"
    compare: bool = False
    wireframe: bool = False
    normals: bool = False
    cull: bool = False
    light_index: int | None = None  # None: all lights; 0..n-1: only that light; n: no direct light
    ambient: bool = True
    shininess: float = 32.0
    show_help: bool = False
    help_page: int = 0
    help_pages: int = 1  # how many pages the help needs in the window as it is (the window's owner says)
    ortho: bool = False
    show_box: bool = False
    show_axes: bool = True
    show_markers: bool = False
    background: int = 0  # index into BACKGROUNDS
    samples: int | None = None  # MSAA samples (U); None: the scene's render.samples, else the GL's default
    max_samples: int = 8  # what the GL has (the window's owner says): U cycles the counts up to it
    running: bool = True
    inspect: bool = False  # the pixel inspector (I)
    probe: tuple[float, float] | None = None  # the cursor, in normalised window coordinates, for the inspector
    term_view: int = 0  # V: 0 the picture, else the TERM_VIEWS[term_view] term alone
    profile: bool = False  # J: the intensity along the cursor's row, under the compare panels
    show_panel: bool = False  # 0: the parameter panel, its values on screen
    param: str = "n"  # the panel's row that + and - change ([ and ] pick another), by its label
    screenshot_requested: bool = False
    lights_requested: bool = False  # print the lights as TOML (the window's owner does the printing)
    message: str = ""  # a notice for the HUD (a load, a save, a shader error)
    message_until: float | None = None  # when it goes (the clock's time); None: until replaced or dismissed
    clock: object = time.monotonic
    camera: OrbitCamera = field(init=False)
    follow: bool = field(init=False)  # lights ride with the camera
    _lights: tuple = field(init=False, repr=False)  # in world or camera-local terms, as ``follow`` says
    # The last scene made for each size, and what it was made of: a frame that changes nothing gets the same
    # Scene object, so what the renderer keeps for a scene (the inspector's facet buffer) stays valid.
    _scenes: dict = field(init=False, repr=False, default_factory=dict)
    _panel: tuple = field(init=False, repr=False, default=())  # params.panel of base: the rows [ ] step through
    _hues: dict = field(init=False, repr=False, default_factory=dict)  # each colour row's hue, kept through 0
    _headlight: bool = field(init=False, repr=False, default=False)  # the scene came with the default lights

    def __post_init__(self):
        self.shininess = self.base.material.shininess
        self._headlight = is_default_scene(self.base)
        self._new_panel()
        self.reset_camera()

    @classmethod
    def for_scene(cls, scene: Scene, shading: str | None = None) -> "ViewerState":
        return cls(base=scene, shading=shading or scene.render.shading)

    # --- input ---------------------------------------------------------------

    def press(self, key: str) -> bool:
        """Apply the binding of ``key``; False when the key is not bound."""
        binding = bindings.KEYMAP.get(key.upper() if len(key) == 1 else key)
        if binding is None:
            return False
        getattr(self, binding.action)(*binding.args)
        return True

    def notify(self, text: str, seconds: float | None = MESSAGE_S) -> None:
        self.message = " ".join(text.split())
        self.message_until = None if seconds is None else self.clock() + seconds

    def expire_message(self) -> bool:
        """Drop a notice whose time is up; True when one went (the picture changed)."""
        if self.message and self.message_until is not None and self.clock() >= self.message_until:
            self.message, self.message_until = "", None
            return True
        return False

    # --- actions (named in bindings.BINDINGS) ------------------------------------

    def shade(self, name: str):
        """Show the shading model called ``name`` (a row of shading_models; its keys say which)."""
        self.shading = name

    def cycle_shading(self):
        names = shading_models.NAMES
        self.shading = names[(names.index(self.shading) + 1) % len(names)] if self.shading in names else names[0]

    def toggle_compare(self):
        self.compare = not self.compare

    def cycle_illumination(self):
        """Every material to the next illumination model after the first object's (phong, blinn, pbr)."""
        now = self.base.illuminations[0]
        following = ILLUMINATIONS[(ILLUMINATIONS.index(now) + 1) % len(ILLUMINATIONS)]
        self.base = self.base.with_illumination(following)
        self.notify(f"illumination: {following}")

    @property
    def follows_cursor(self) -> bool:
        """Whether the picture depends on where the cursor is: the inspector, or the profile of its row."""
        return self.inspect or (self.profile and self.compare)

    def toggle_shadows(self):
        """Cast shadows on or off for the lights L has selected: on for all of them unless all have them already."""
        chosen = self._selected()
        if not chosen:
            self.notify("no direct light selected: no shadow to cast")
            return
        on = not all(self._lights[i].shadows for i in chosen)
        self._lights = tuple(dataclasses.replace(l, shadows=on) if i in chosen else l for i, l in enumerate(self._lights))
        which = "the lights" if self.light_index is None else self.lights_label()
        self.notify(f"cast shadows {'on' if on else 'off'} for {which}")

    def toggle_inspector(self):
        self.inspect = not self.inspect
        self.notify("inspector on: point at the surface" if self.inspect else "inspector off")

    def cycle_terms(self):
        self.term_view = (self.term_view + 1) % len(TERM_VIEWS)
        self.notify(f"showing {TERM_VIEWS[self.term_view]}")

    def toggle_profile(self):
        self.profile = not self.profile
        if self.profile and not self.compare:
            self.compare = True
        self.notify("profile of the cursor's row (a window at least 200 pixels tall)" if self.profile else "profile off")

    def toggle_wireframe(self):
        self.wireframe = not self.wireframe

    def toggle_normals(self):
        self.normals = not self.normals

    def toggle_cull(self):
        self.cull = not self.cull

    def cycle_lights(self):
        count = len(self.direct_lights)
        if count == 0:
            self.light_index = None
        elif self.light_index is None:
            self.light_index = 0
        else:
            self.light_index = None if self.light_index >= count else self.light_index + 1
        self.notify(f"{self.lights_label()} (ctrl+drag moves {'them' if self.light_index is None else 'it'})"
                    if self.light_index != count else self.lights_label())

    def toggle_ambient(self):
        self.ambient = not self.ambient

    def param_up(self):
        self._step(True)

    def param_down(self):
        self._step(False)

    def next_param(self):
        self._pick(1)

    def previous_param(self):
        self._pick(-1)

    def toggle_panel(self):
        self.show_panel = not self.show_panel

    def _pick(self, by: int):
        rows = self._panel
        i = next((i for i, p in enumerate(rows) if p.label == self.param), 0)
        self.param = rows[(i + by) % len(rows)].label
        self.show_panel = True
        self.notify(f"{self.param} = {params.shown(self.param_value(self.selected_param()))} (+ and - change it)")

    def _step(self, up: bool):
        p = self.selected_param()
        v = params.stepped(p, self.param_value(p), up)
        try:
            self.set(params.set_text(self.base, p, v))
        except ShadeviewError as exc:  # a step the scene rules refuse (a cone narrower than its inner edge)
            self.notify(str(exc), ERROR_S)
            return
        self.notify(f"{p.label} = {params.shown(v)}")

    def reset_camera(self):
        """The first frame exactly: the scene's camera, and its lights where they started."""
        center, radius = self.base.bounds
        self.camera = OrbitCamera.from_camera(self.base.camera, center, radius)
        self.follow = False
        self._lights = self.base.lights
        if self._headlight:
            self.toggle_follow(quiet=True)

    def toggle_follow(self, quiet: bool = False):
        """Lights ride with the camera, or stay in the world; either way they stay where they are now."""
        r, eye = self.camera.matrix, self.camera.eye
        if self.follow:
            self._lights = tuple(_moved(l, lambda p: eye + r @ p, lambda d: r @ d) for l in self._lights)
        else:
            self._lights = tuple(_moved(l, lambda p: r.T @ (p - eye), lambda d: r.T @ d) for l in self._lights)
        self.follow = not self.follow
        if not quiet:
            self.notify("lights follow the camera" if self.follow else "lights stay in the world")

    def cycle_samples(self):
        counts = [n for n in SAMPLE_COUNTS if n <= self.max_samples] or [1]
        now = self.samples or self.base.render.samples or 1
        self.samples = counts[(counts.index(now) + 1) % len(counts)] if now in counts else counts[0]

    def toggle_ortho(self):
        self.ortho = not self.ortho

    def view_front(self):
        self._preset("front")

    def view_back(self):
        self._preset("back")

    def view_left(self):
        self._preset("left")

    def view_right(self):
        self._preset("right")

    def view_top(self):
        self._preset("top")

    def view_bottom(self):
        self._preset("bottom")

    def _preset(self, name: str):
        self.camera.look_from(*PRESETS[name])
        self.notify(f"{name} view")

    def frame_all(self):
        self.camera.frame(*self.base.bounds)

    def toggle_box(self):
        self.show_box = not self.show_box

    def toggle_axes(self):
        self.show_axes = not self.show_axes

    def toggle_markers(self):
        self.show_markers = not self.show_markers

    def cycle_background(self):
        self.background = (self.background + 1) % len(BACKGROUNDS)
        self.notify(BACKGROUND_NAMES[self.background])

    def request_lights(self):
        self.lights_requested = True

    def request_screenshot(self):
        self.screenshot_requested = True

    def toggle_help(self):
        """Show the help; in a window too small for all of it, each press shows the next page, then hides it."""
        if not self.show_help:
            self.show_help, self.help_page = True, 0
        elif self.help_page + 1 < self.help_pages:
            self.help_page += 1
        else:
            self.show_help = False

    def dismiss_message(self):
        self.message, self.message_until = "", None

    def quit(self):
        self.running = False

    # --- the mouse -------------------------------------------------------------

    def drag_lights(self, p0: tuple[float, float], p1: tuple[float, float]) -> None:
        """Turn the selected lights about the target with the cursor, as an orbit drag turns the object."""
        q = arcball_rotation(p0, p1)
        r = self.camera.matrix
        local = np.stack([pyrr.quaternion.apply_to_vector(q, e) for e in np.eye(3)], axis=1)
        turn = r @ local @ r.T  # the screen-space turn, in world axes
        target, eye = self.camera.target, self.camera.eye
        lights, world = list(self._lights), self.world_lights()
        for i in self._selected():
            now = _moved(world[i], lambda p: target + turn @ (p - target), lambda d: turn @ d)
            lights[i] = _moved(now, lambda p: r.T @ (p - eye), lambda d: r.T @ d) if self.follow else now
        self._lights = tuple(lights)
        self.show_markers = True

    def _selected(self) -> list[int]:
        """Indices into the scene's lights of the direct lights L has selected."""
        direct = [i for i, l in enumerate(self._lights) if l.type != "ambient"]
        if self.light_index is None:
            return direct
        return direct[self.light_index:self.light_index + 1]

    # --- what to draw --------------------------------------------------------

    @property
    def direct_lights(self):
        return [l for l in self.base.lights if l.type != "ambient"]

    def world_lights(self) -> tuple:
        """Every light of the scene (none switched off), where it is now in the world."""
        if not self.follow:
            return self._lights
        r, eye = self.camera.matrix, self.camera.eye
        return tuple(_moved(l, lambda p: eye + r @ p, lambda d: r @ d) for l in self._lights)

    def marked_lights(self) -> list[tuple[object, bool]]:
        """Each direct light in world coordinates, and whether L has selected it (for the markers)."""
        world, chosen = self.world_lights(), set(self._selected())
        return [(l, i in chosen) for i, l in enumerate(world) if l.type != "ambient"]

    def lights(self):
        world = self.world_lights()
        ambient = [l for l in world if l.type == "ambient"] if self.ambient else []
        direct = [l for l in world if l.type != "ambient"]
        if self.light_index is not None:
            direct = direct[self.light_index:self.light_index + 1]
        return tuple(ambient + direct)

    def scene(self, width: int, height: int) -> Scene:
        material = dataclasses.replace(self.base.material, shininess=self.shininess)
        background = BACKGROUNDS[self.background] or self.base.render.background
        render = dataclasses.replace(self.base.render, width=width, height=height, shading=self.shading,
                                     background=background, samples=self.samples or self.base.render.samples)
        lights, camera = self.lights(), self.camera.to_camera(self.base.camera)
        made = (self.base, material, lights, camera, render)
        cached = self._scenes.get((width, height))
        if cached is not None and cached[0][0] is self.base and cached[0][1:] == made[1:]:
            return cached[1]
        scene = self.base.replace(material=material, lights=lights, camera=camera, render=render)
        if len(self._scenes) > 8:
            self._scenes.clear()
        self._scenes[(width, height)] = (made, scene)
        return scene

    def replace_scene(self, scene: Scene) -> None:
        """A new mesh dropped on the window: keep the toggles, frame the new mesh."""
        self.base = scene
        self.light_index = None
        self.shininess = scene.material.shininess
        self._headlight = is_default_scene(scene)
        self._hues = {}
        self._new_panel()
        self.reset_camera()

    # --- the parameter panel: every change a --set line --------------------------

    def set(self, text: str) -> None:
        """Apply one ``--set KEY=VALUE`` line to what is shown, checked by the scene rules as the command line's
        (``shadeview.io.overrides``); a bad key or value raises its one-line ShadeviewError and changes nothing.
        The scene's lights change where they are now (moved, following the camera), and where R puts them back."""
        o = overrides.parse(text)
        base = self.base
        if base.material.shininess != self.shininess:  # n set on the state itself (a test, an old caller)
            base = base.replace(material=dataclasses.replace(base.material, shininess=self.shininess))
        new = overrides.apply(base, [o])
        root = o.path[0]
        if root in ("lights", "ambient"):
            now = overrides.apply(base.replace(lights=self.world_lights()), [o]).lights
            r, eye = self.camera.matrix, self.camera.eye
            self._lights = (tuple(_moved(l, lambda p: r.T @ (p - eye), lambda d: r.T @ d) for l in now)
                            if self.follow else now)
        self.base, self.shininess = new, new.material.shininess
        if root == "camera":
            self.camera = OrbitCamera.from_camera(new.camera, *new.bounds)
        elif root == "render":  # what the state holds itself: the model shown, U's samples, K's background
            key = o.path[1]
            self.shading = new.render.shading if key == "shading" else self.shading
            self.samples = new.render.samples if key == "samples" else self.samples
            self.background = 0 if key == "background" else self.background
        if self.light_index is not None and self.light_index > len(self.direct_lights):
            self.light_index = None
        self._new_panel()

    def _new_panel(self) -> None:
        self._panel = params.panel(self.base, self._hues)
        self._hues.update({p.key: p.hue for p in self._panel if p.kind == "rgb"})

    @property
    def panel(self) -> tuple:
        """The panel's rows (``params.Param``) for the scene as it is now."""
        return self._panel

    def selected_param(self):
        return next((p for p in self._panel if p.label == self.param), self._panel[3])  # else n

    def param_value(self, p) -> float:
        return self.shininess if p.key == params.SHININESS else params.value(self.base, p)

    def panel_values(self) -> list[float]:
        return [self.param_value(p) for p in self._panel]

    def lights_toml(self) -> str:
        """The lights as they are now, in world coordinates, as a scene file's ``[[lights]]`` tables."""
        out = []
        for light in self.world_lights():
            out += ["[[lights]]", f'type = "{light.type}"']
            out += [f"{name} = {_toml_value(value)}" for name, value in dataclasses.asdict(light).items()
                    if name != "type" and value is not None and not (name == "shadows" and value is False)]
            out.append("")
        return "\n".join(out)

    def lights_label(self) -> str:
        count = len(self.direct_lights)
        if self.light_index is None:
            return "all lights"
        if self.light_index >= count:
            return "no direct light"
        return f"light {self.light_index + 1} of {count} ({self.direct_lights[self.light_index].type})"

    def status(self, frame_ms: float | None = None) -> str:
        lights = self.lights_label().split(" (")[0]
        mesh = self.base.merged_mesh
        parts = ["compare" if self.compare else self.shading, lights, "ambient on" if self.ambient else "ambient off",
                 f"n={self.shininess:g}", f"{mesh.n_faces:,} triangles", f"{len(mesh.positions):,} vertices",
                 "headlight" if self.follow else "world lights",
                 "/".join(self.base.illuminations),
                 # README "Colour management": which of the two rules the picture follows, and why
                 ("sRGB output" if self.base.srgb else "linear output")
                 + (" (glTF's default)" if self.base.render.srgb is None and self.base.srgb else "")]
        if self.base.lights_note:  # a glTF file's own lights, or the scene file's over them
            parts.append(f"lights: {self.base.lights_note}")
        shadowed = sum(1 for l in self._lights if getattr(l, "shadows", False))
        if shadowed:
            parts.append(f"shadows: {shadowed} light{'s' if shadowed > 1 else ''}")
        samples = self.samples or self.base.render.samples or 1
        if samples > 1:
            parts.append(f"{samples}× MSAA")
        if self.ortho:
            parts.append("orthographic")
        if self.cull:
            parts.append("culling")
        if frame_ms is not None:
            parts.append(f"{frame_ms:.1f} ms")
        return " | ".join(parts)


def _moved(light, position, direction):
    """``light`` with its position and direction mapped (the maps take and return float64 3-vectors)."""
    changes = {}
    if hasattr(light, "position"):
        changes["position"] = tuple(float(v) for v in position(np.asarray(light.position, np.float64)))
    if hasattr(light, "direction"):
        changes["direction"] = tuple(float(v) for v in direction(np.asarray(light.direction, np.float64)))
    return dataclasses.replace(light, **changes) if changes else light


def _toml_value(value) -> str:
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(round(float(value), 6))
