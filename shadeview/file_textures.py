"""How a file's diffuse textures wrap, and where an MTL's map_Kd options put them. No GL, no trimesh.

trimesh reads the pictures but drops how they are sampled, so that is read
here from the files themselves: glTF's samplers (``wrapS``/``wrapT``: repeat,
clamp to edge, mirrored repeat) and MTL's ``map_Kd`` options (``-clamp on``,
``-o`` offset, ``-s`` scale). trimesh also takes a ``map_Kd`` line's options
for part of the picture's file name and so loses the picture; the name is
parsed here as the MTL format defines it, and the picture loaded from it.
"""

from __future__ import annotations

import mmap
import os
import re
from dataclasses import dataclass
from urllib.parse import unquote

from .errors import warn

GLTF_WRAPS = {10497: "repeat", 33071: "clamp", 33648: "mirror"}  # GL_REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT
REPEAT = ("repeat", "repeat")


@dataclass(frozen=True)
class TextureHint:
    """What a file says of one material's diffuse texture, beyond the picture trimesh gives."""

    wrap: tuple[str, str] = REPEAT  # (u, v)
    offset: tuple[float, float] = (0.0, 0.0)  # MTL -o: uv' = uv * scale + offset
    scale: tuple[float, float] = (1.0, 1.0)
    picture: str | None = None  # MTL: the picture's path, for when trimesh could not open it

    @property
    def moves_uvs(self) -> bool:
        return self.offset != (0.0, 0.0) or self.scale != (1.0, 1.0)


class Hints:
    """The hints of one file, looked up by a trimesh material (by its name, which both formats keep)."""

    def __init__(self, by_name: dict[str, TextureHint] | None = None, shared: TextureHint | None = None):
        self.by_name = by_name or {}
        self.shared = shared or TextureHint()

    def for_material(self, material) -> TextureHint:
        return self.by_name.get(getattr(material, "name", None), self.shared)


def hints_for(path: str, document: dict | None = None) -> Hints:
    """The texture hints of a glTF (its parsed JSON ``document``) or OBJ file; empty for any other."""
    suffix = os.path.splitext(path)[1].lower()
    if document is not None:
        for name in missing_pictures(document, path):
            warn(f"{path}: the picture {name} is missing; the base colour factor is used")
        return gltf_hints(document)
    if suffix == ".obj":
        return Hints(mtl_hints(path))
    return Hints()


def missing_pictures(doc: dict, path: str) -> list[str]:
    """The image files a glTF names (percent-decoded, beside it) that are not there."""
    folder = os.path.dirname(os.path.abspath(path))
    missing = []
    for image in doc.get("images") or []:
        uri = image.get("uri") if isinstance(image, dict) else None
        if isinstance(uri, str) and not uri.startswith("data:") and not os.path.isfile(os.path.join(folder, unquote(uri))):
            missing.append(unquote(uri))
    return missing


def gltf_hints(doc: dict) -> Hints:
    """Each material's base-colour wrap modes, by material name (names given once only); a file whose
    textures all wrap alike gives that to every material, named or not."""
    textures, samplers = doc.get("textures") or [], doc.get("samplers") or []

    def wrap_of(info) -> tuple[str, str] | None:
        if not isinstance(info, dict) or not isinstance(info.get("index"), int):
            return None
        if not 0 <= info["index"] < len(textures) or not isinstance(textures[info["index"]], dict):
            return None
        s = textures[info["index"]].get("sampler")
        sampler = samplers[s] if isinstance(s, int) and 0 <= s < len(samplers) else {}
        sampler = sampler if isinstance(sampler, dict) else {}
        return (GLTF_WRAPS.get(sampler.get("wrapS", 10497), "repeat"), GLTF_WRAPS.get(sampler.get("wrapT", 10497), "repeat"))

    wraps, names = [], []
    for material in doc.get("materials") or []:
        if not isinstance(material, dict):
            continue
        pbr = material.get("pbrMetallicRoughness")
        wrap = wrap_of(pbr.get("baseColorTexture")) if isinstance(pbr, dict) else None
        if wrap is not None:
            wraps.append(wrap)
            names.append(material.get("name"))
    counts = {n: names.count(n) for n in names}
    by_name = {n: TextureHint(w) for n, w in zip(names, wraps) if isinstance(n, str) and counts[n] == 1}
    shared = TextureHint(wraps[0]) if wraps and all(w == wraps[0] for w in wraps) else None
    return Hints(by_name, shared)


_MTLLIB = re.compile(rb"^[ \t]*mtllib[ \t]+([^\r\n]+)", re.MULTILINE)
# MTL texture options and how many values each takes (o, s, t take one to three numbers).
_OPTIONS = {"-blendu": 1, "-blendv": 1, "-bm": 1, "-boost": 1, "-cc": 1, "-clamp": 1, "-imfchan": 1, "-mm": 2,
            "-texres": 1, "-type": 1, "-o": 3, "-s": 3, "-t": 3}


def mtl_hints(obj_path: str) -> dict[str, TextureHint]:
    """The map_Kd hints of every material in the MTL files an OBJ names (missing files give none)."""
    folder = os.path.dirname(os.path.abspath(obj_path))
    out: dict[str, TextureHint] = {}
    for lib in _mtllibs(obj_path):
        path = os.path.join(folder, lib)
        try:
            with open(path, "rb") as fh:
                text = fh.read(16 << 20).decode("utf-8", errors="replace")
        except OSError:
            warn(f"{obj_path}: its material library {lib} is missing or unreadable; the default material is used")
            continue
        name = None
        for line in text.splitlines():
            words = line.strip().split()
            if not words:
                continue
            key = words[0].lower()
            if key == "newmtl":
                name = " ".join(words[1:])
            elif key == "map_kd" and name is not None:
                hint = parse_map(words[1:], os.path.dirname(path))
                if hint is not None:
                    out[name] = hint
    return out


def _mtllibs(obj_path: str) -> list[str]:
    """The files named by the OBJ's mtllib lines, found without reading the whole file into memory."""
    try:
        with open(obj_path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
            if data.find(b"mtllib") < 0:
                return []
            names = []
            for m in _MTLLIB.finditer(data):
                names.append(m.group(1).decode("utf-8", errors="replace").strip())
            return names
    except (OSError, ValueError):  # ValueError: an empty file cannot be mapped
        return []


def parse_map(args: list[str], folder: str) -> TextureHint | None:
    """A map_Kd statement's options and picture (the words after ``map_Kd``), as the MTL format defines them."""
    clamp, offset, scale = False, [0.0, 0.0], [1.0, 1.0]
    i = 0
    while i < len(args) and args[i].lower() in _OPTIONS:
        option, most = args[i].lower(), _OPTIONS[args[i].lower()]
        values = []
        i += 1
        while i < len(args) and len(values) < most and (option not in ("-o", "-s", "-t") or _is_number(args[i])):
            values.append(args[i])
            i += 1
            if option not in ("-o", "-s", "-t", "-mm"):
                break
        if option == "-clamp":
            clamp = bool(values) and values[0].lower() == "on"
        elif option in ("-o", "-s") and values:
            target = offset if option == "-o" else scale
            nums = [float(v) for v in values[:2]]
            target[: len(nums)] = nums  # one value sets u only, as the format says
    picture = " ".join(args[i:]).strip()
    if not picture:
        return None
    wrap = ("clamp", "clamp") if clamp else REPEAT
    return TextureHint(wrap, (offset[0], offset[1]), (scale[0], scale[1]), os.path.join(folder, picture.replace("\\", "/")))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
