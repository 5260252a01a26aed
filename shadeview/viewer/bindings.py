"""Every key of the viewer in one table: the state, the help overlay, the
browser's page and the README section are all generated from it.

The shading models' keys come from their rows in ``shading_models.MODELS``, so a
model added there gets its key, its help line and its state here.
"""

from __future__ import annotations

from dataclasses import dataclass

from shadeview.model import shading_models


@dataclass(frozen=True)
class Binding:
    keys: tuple[str, ...]  # key names as the window reports them: "F", "1", "TAB", "+", "ESCAPE"
    action: str  # a method name of ViewerState
    help: str
    args: tuple = ()  # what the action is called with: a shading model's name for "shade"


_NUMBERS = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine")


def _model_bindings(models) -> tuple[Binding, ...]:
    count = _NUMBERS[len(models)] if len(models) < len(_NUMBERS) else str(len(models))
    return tuple(Binding(m.keys, "shade", m.help, (m.name,)) for m in models if m.keys) + (
        Binding(("TAB",), "cycle_shading", f"cycle the {count} shading models"),
        Binding(("C",), "toggle_compare", f"compare: {' | '.join(m.label for m in models)} side by side"),
    )


_OTHERS: tuple[Binding, ...] = (
    Binding(("I",), "toggle_inspector", "pixel inspector: the terms under the cursor"),
    Binding(("V",), "cycle_terms", "each term alone, then their sum"),
    Binding(("J",), "toggle_profile", "profile of the cursor's row (compare)"),
    Binding(("W",), "toggle_wireframe", "wireframe overlay"),
    Binding(("N",), "toggle_normals", "show vertex normals"),
    Binding(("B",), "toggle_cull", "back-face culling on or off"),
    Binding(("X",), "toggle_box", "bounding box"),
    Binding(("Z",), "toggle_axes", "axes gizmo in the corner"),
    Binding(("K",), "cycle_background", "background: the scene's, dark grey, white"),
    Binding(("L",), "cycle_lights", "select the lights: all, each alone, none"),
    Binding(("E",), "toggle_follow", "lights follow the camera (headlight) or stay in the world"),
    Binding(("M",), "toggle_markers", "light markers"),
    Binding(("Y",), "toggle_shadows", "cast shadows of the selected lights"),
    Binding(("T",), "request_lights", "print the lights as TOML to stdout"),
    Binding(("A",), "toggle_ambient", "ambient light on or off"),
    Binding(("+",), "param_up", "raise the panel's parameter (n unless [ or ] picked another)"),
    Binding(("-",), "param_down", "lower the panel's parameter"),
    Binding(("]",), "next_param", "next parameter: ka, kd, ks, n, Ia, each light's Ip, c, l, q, cone"),
    Binding(("[",), "previous_param", "previous parameter"),
    Binding(("0",), "toggle_panel", "the parameter panel and its values"),
    Binding(("U",), "cycle_samples", "anti-aliasing: 1, 2, 4, 8 samples (MSAA)"),
    Binding(("O",), "toggle_ortho", "orthographic or perspective projection"),
    Binding(("/",), "cycle_illumination", "illumination: phong, blinn, pbr"),
    Binding(("4",), "view_front", "front view (from +Z)"),
    Binding(("5",), "view_back", "back view (from -Z)"),
    Binding(("6",), "view_left", "left view (from -X)"),
    Binding(("7",), "view_right", "right view (from +X)"),
    Binding(("8",), "view_top", "top view (from +Y)"),
    Binding(("9",), "view_bottom", "bottom view (from -Y)"),
    Binding(("HOME", "."), "frame_all", "frame the whole scene"),
    Binding(("R",), "reset_camera", "reset the camera and the lights"),
    Binding(("S",), "request_screenshot", "save a PNG screenshot of the window"),
    Binding(("D",), "dismiss_message", "dismiss the message"),
    Binding(("H",), "toggle_help", "this help"),
    Binding(("Q", "ESCAPE"), "quit", "quit"),
)


def build(models=None) -> tuple[Binding, ...]:
    """The viewer's bindings for ``models`` (the table's rows unless told), the models' keys first.
    A key bound twice is a mistake in the table: it raises ValueError naming the key."""
    bindings = _model_bindings(shading_models.MODELS if models is None else models) + _OTHERS
    seen: dict[str, str] = {}
    for b in bindings:
        for key in b.keys:
            if key in seen:
                raise ValueError(f"key {key!r} is bound to both {seen[key]!r} and {b.help!r}")
            seen[key] = b.help
    return bindings


def keymap(bindings) -> dict[str, Binding]:
    return {key: b for b in bindings for key in b.keys}


BINDINGS: tuple[Binding, ...] = build()
KEYMAP: dict[str, Binding] = keymap(BINDINGS)

_SHOWN = {"TAB": "Tab", "ESCAPE": "Esc", "HOME": "Home"}

MOUSE = (("left-drag", "orbit"), ("right- or shift-drag", "pan"), ("ctrl+left-drag", "move the selected lights"),
         ("wheel", "zoom toward the cursor"), ("drop files", "add them (Shift: replace)"))


def key_label(binding: Binding) -> str:
    return ", ".join(_SHOWN.get(k, k) for k in binding.keys)


def help_rows() -> list[tuple[str, str]]:
    """(keys, what they do) for the help overlay, which sets them in two aligned columns."""
    return [(key_label(b), b.help) for b in BINDINGS] + [("", "")] + list(MOUSE)


def help_lines() -> list[str]:
    width = max(len(key_label(b)) for b in BINDINGS)
    lines = [f"{key_label(b):<{width}}  {b.help}" for b in BINDINGS]
    # (The browser's page builds its mouse help from MOUSE.)
    return lines + ["", "left-drag: orbit   right- or shift-drag: pan   wheel: zoom   drop files: add (Shift: replace)"]


def markdown_table() -> str:
    """The README's key table (tests check the README holds exactly this)."""
    rows = ["| key | action |", "|-----|--------|"]
    rows += ["| " + ", ".join(f"`{_SHOWN.get(k, k)}`" for k in b.keys) + f" | {b.help} |" for b in BINDINGS]
    return "\n".join(rows)


if __name__ == "__main__":  # python -m shadeview.viewer.bindings > the README's key table
    print(markdown_table())
