"""What the pixel inspector's formula is given, as a student reads it off the scene: the material in its
illumination model's keys (ka, kd, ks, n, or pbr's base_color, metallic, roughness, ior, and C and E where
present), the eye, each light's type, intensity and geometry; and the panel's number formats. No GL.
"""

from __future__ import annotations

import numpy as np


def scene_inputs(scene, material, color, emission) -> dict:
    """The formula's givens, as a student reads them off the scene: the material (ka, kd, ks, n, and C and E
    where present), the eye, and each light's type, Ip and geometry (attenuation, the cone)."""
    m = {"ka": material.ka, "kd": material.kd, "ks": material.ks, "n": material.shininess,
         "illumination": material.illumination}
    if material.illumination == "pbr":
        m = {"illumination": "pbr", "base_color": material.base_color, "metallic": material.metallic,
             "roughness": material.roughness, "ior": material.ior}
    if color is not None:
        m["C"] = color
    if np.any(emission):
        m["E"] = emission
    lights = []
    for i, light in enumerate(scene.lights):
        item = {"index": i, "type": light.type, "Ip" if light.type != "ambient" else "Ia": light.intensity}
        for key in ("position", "direction", "attenuation", "cutoff"):
            if hasattr(light, key):
                item[key] = getattr(light, key)
        if light.type == "spot":
            item |= {"inner": light.inner_deg, "exponent": light.exponent}
        lights.append(item)
    return _plain({"material": m, "eye": scene.camera.eye, "lights": lights})


def input_lines(e) -> list[str]:
    """The formula's givens: the material, the eye, each light's type, intensity and geometry."""
    m = e.inputs.get("material", {})
    if m.get("illumination") == "pbr":
        given = (f"inputs: material pbr base_color {_v(m['base_color'], 3)}  metallic {m['metallic']:g}  "
                 f"roughness {m['roughness']:g}  ior {m['ior']:g}")
    else:
        given = ("inputs: material " + ("blinn " if m.get("illumination") == "blinn" else "") + "ka " + _v(m["ka"], 3)
                 + "  kd " + _v(m["kd"], 3) + "  ks " + _v(m["ks"], 3) + f"  n {m['n']:g}")
    out = [given + ("  C " + _v(m["C"]) if "C" in m else "") + ("  E " + _v(m["E"]) if "E" in m else ""),
           "  eye " + _v(e.inputs["eye"], 3)]
    for light in e.inputs["lights"]:
        parts = [f"  light {light['index']} {light['type']}", "Ia " + _v(light["Ia"], 3) if "Ia" in light
                 else "Ip " + _v(light["Ip"], 3)]
        parts += [f"{k} {_v(light[k], 3)}" for k in ("position", "direction") if k in light]
        if "attenuation" in light:
            parts.append("attenuation (c, l, q) " + _v(light["attenuation"], 3))
        if "cutoff" in light:
            parts.append(f"cone cutoff {light['cutoff']:g}° inner {light['inner']:g}° exponent {light['exponent']:g}")
        out.append("  ".join(parts))
    return out


def _plain(value):
    """JSON's types: arrays as lists of floats, NumPy scalars as Python's."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def _v(v, digits: int = 4) -> str:
    return "(" + ", ".join(f"{float(c):.{digits}f}" for c in np.ravel(v)) + ")"
