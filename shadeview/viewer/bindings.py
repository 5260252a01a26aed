"""Every key of the viewer in one table: the state, the help overlay and the
README section are all generated from it."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Binding:
    keys: tuple[str, ...]  # key names as the window reports them: "F", "1", "TAB", "+", "ESCAPE"
    action: str  # a method name of ViewerState
    help: str


BINDINGS: tuple[Binding, ...] = (
    Binding(("F", "1"), "shade_flat", "flat (Lambert) shading"),
    Binding(("G", "2"), "shade_gouraud", "Gouraud shading"),
    Binding(("P", "3"), "shade_phong", "Phong shading"),
    Binding(("TAB",), "cycle_shading", "cycle the three shading models"),
    Binding(("C",), "toggle_compare", "compare: flat | Gouraud | Phong side by side"),
    Binding(("W",), "toggle_wireframe", "wireframe overlay"),
    Binding(("N",), "toggle_normals", "show vertex normals"),
    Binding(("B",), "toggle_cull", "back-face culling on or off"),
    Binding(("L",), "cycle_lights", "cycle the lights: all, then each alone"),
    Binding(("A",), "toggle_ambient", "ambient light on or off"),
    Binding(("+",), "shininess_up", "raise shininess n"),
    Binding(("-",), "shininess_down", "lower shininess n"),
    Binding(("R",), "reset_camera", "reset the camera"),
    Binding(("S",), "request_screenshot", "save a PNG screenshot of the window"),
    Binding(("H",), "toggle_help", "this help"),
    Binding(("Q", "ESCAPE"), "quit", "quit"),
)

KEYMAP: dict[str, str] = {key: b.action for b in BINDINGS for key in b.keys}

_SHOWN = {"TAB": "Tab", "ESCAPE": "Esc"}


def key_label(binding: Binding) -> str:
    return ", ".join(_SHOWN.get(k, k) for k in binding.keys)


def help_lines() -> list[str]:
    width = max(len(key_label(b)) for b in BINDINGS)
    lines = [f"{key_label(b):<{width}}  {b.help}" for b in BINDINGS]
    return lines + ["", "left-drag: orbit   right- or shift-drag: pan   wheel: zoom   drop a file: load it"]


def markdown_table() -> str:
    """The README's key table (tests check the README holds exactly this)."""
    rows = ["| key | action |", "|-----|--------|"]
    rows += ["| " + ", ".join(f"`{_SHOWN.get(k, k)}`" for k in b.keys) + f" | {b.help} |" for b in BINDINGS]
    return "\n".join(rows)


if __name__ == "__main__":  # python -m shadeview.viewer.bindings > the README's key table
    print(markdown_table())
