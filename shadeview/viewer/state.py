"""What the viewer shows, as plain Python: no GL, no window.

Keys arrive as names ("G", "TAB", "+") and turn into method calls through the
binding table; ``scene()`` derives the Scene the renderer draws.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..scene import SHADINGS, AmbientLight, Scene
from .bindings import KEYMAP
from .orbit import OrbitCamera

MAX_SHININESS = 4096.0


@dataclass
class ViewerState:
    base: Scene
    shading: str = "phong"
    compare: bool = False
    wireframe: bool = False
    normals: bool = False
    cull: bool = False
    light_index: int | None = None  # None: all lights; else only this non-ambient light
    ambient: bool = True
    shininess: float = 32.0
    show_help: bool = False
    running: bool = True
    screenshot_requested: bool = False
    message: str = ""  # a one-line notice for the HUD (a load or shader error)
    camera: OrbitCamera = field(init=False)

    def __post_init__(self):
        self.shininess = self.base.material.shininess
        self.reset_camera()

    @classmethod
    def for_scene(cls, scene: Scene, shading: str | None = None) -> "ViewerState":
        return cls(base=scene, shading=shading or scene.render.shading)

    # --- input ---------------------------------------------------------------

    def press(self, key: str) -> bool:
        """Apply the binding of ``key``; False when the key is not bound."""
        action = KEYMAP.get(key.upper() if len(key) == 1 else key)
        if action is None:
            return False
        getattr(self, action)()
        return True

    # --- actions (named in bindings.BINDINGS) ------------------------------------

    def shade_flat(self):
        self.shading = "flat"

    def shade_gouraud(self):
        self.shading = "gouraud"

    def shade_phong(self):
        self.shading = "phong"

    def cycle_shading(self):
        self.shading = SHADINGS[(SHADINGS.index(self.shading) + 1) % len(SHADINGS)]

    def toggle_compare(self):
        self.compare = not self.compare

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
            self.light_index = None if self.light_index + 1 >= count else self.light_index + 1

    def toggle_ambient(self):
        self.ambient = not self.ambient

    def shininess_up(self):
        self.shininess = min(MAX_SHININESS, max(1.0, self.shininess * 2.0))

    def shininess_down(self):
        self.shininess = self.shininess / 2.0 if self.shininess >= 2.0 else 0.0

    def reset_camera(self):
        mesh = self.base.mesh
        self.camera = OrbitCamera.from_camera(self.base.camera, mesh.center, mesh.radius)

    def request_screenshot(self):
        self.screenshot_requested = True

    def toggle_help(self):
        self.show_help = not self.show_help

    def quit(self):
        self.running = False

    # --- what to draw --------------------------------------------------------

    @property
    def direct_lights(self):
        return [l for l in self.base.lights if not isinstance(l, AmbientLight)]

    def lights(self):
        ambient = [l for l in self.base.lights if isinstance(l, AmbientLight)] if self.ambient else []
        direct = self.direct_lights
        if self.light_index is not None:
            direct = [direct[self.light_index]]
        return tuple(ambient + direct)

    def scene(self, width: int, height: int) -> Scene:
        material = dataclasses.replace(self.base.material, shininess=self.shininess)
        render = dataclasses.replace(self.base.render, width=width, height=height, shading=self.shading)
        return dataclasses.replace(self.base, material=material, lights=self.lights(),
                                   camera=self.camera.to_camera(self.base.camera), render=render)

    def replace_scene(self, scene: Scene) -> None:
        """A new mesh dropped on the window: keep the toggles, frame the new mesh."""
        self.base = scene
        self.light_index = None
        self.shininess = scene.material.shininess
        self.reset_camera()

    def status(self, frame_ms: float | None = None) -> str:
        lights = "all lights" if self.light_index is None else f"light {self.light_index + 1} of {len(self.direct_lights)}"
        parts = ["compare" if self.compare else self.shading, lights, "ambient on" if self.ambient else "ambient off",
                 f"n={self.shininess:g}", f"{self.base.mesh.n_faces:,} triangles"]
        if self.cull:
            parts.append("culling")
        if frame_ms is not None:
            parts.append(f"{frame_ms:.1f} ms")
        return " | ".join(parts)
