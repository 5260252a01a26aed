"""The Khronos glTF sample models, each beside its own screenshot, with its verdict, in one picture.

    python benchmarks/gltf_gallery.py MODELS_DIR -o benchmarks/gltf_gallery.jpg --table benchmarks/gltf_gallery.md

MODELS_DIR holds the sample models as the Khronos repositories lay them out:
``NAME/glTF-Binary/NAME.glb`` (or ``NAME/glTF/NAME.gltf``) and ``NAME/screenshot/screenshot.png``
(or ``.jpg``). Nothing is downloaded: point it at a checkout. A model whose .gltf names a buffer or
picture the checkout lacks (a stored copy without its large files) is left out, named: it would be
judged on what is missing. Each model is rendered by ``shadeview render``'s path at the default
settings, as a new user opens it (the file's own framing, its lights or the default ones, Phong
shading, glTF's BRDF, sRGB output); the screenshots use image-based lighting, so tone and highlights
differ from any render under punctual lights, while parts, colours at full light, textures, cut-outs,
the still pose and which faces show must not. A model shadeview refuses shows its one-line reason.

Each tile's header carries the verdict that ``--verdicts`` (default: gltf_gallery_verdicts.toml
beside this script) gives it after a person has looked: green "right", red "wrong: cause", grey when
no verdict is written. ``--table`` writes the verdicts, their counts and what differs as Markdown.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import textwrap
import tomllib
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from shadeview import Renderer, Scene, ShadeviewError
from shadeview.io.writers import atomic_write, write_image

CELL = 160  # pixels a side of each tile
COLUMNS = 4  # models a row
HEADER = 18  # the name and verdict bar above each pair
VERDICTS = Path(__file__).with_name("gltf_gallery_verdicts.toml")
COLOURS = {"right": (205, 240, 205), "wrong": (250, 205, 205), None: (225, 225, 225)}


def read_verdicts(path: Path) -> dict[str, tuple[str, str]]:
    """{model: (verdict, what differs)} from a TOML file of ``Name = ["right" | "wrong", "what differs"]``
    lines; a wrong model must name its cause."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise SystemExit(f"gltf_gallery: {path}: {exc}") from None
    out = {}
    for name, entry in data.items():
        ok = (isinstance(entry, list) and len(entry) == 2 and entry[0] in ("right", "wrong")
              and isinstance(entry[1], str) and (entry[0] == "right" or entry[1].strip()))
        if not ok:
            raise SystemExit(f"gltf_gallery: {path}: {name}: expected [\"right\" | \"wrong\", \"what differs\"]"
                             " (a wrong one names its cause)")
        out[name] = (entry[0], entry[1])
    return out


def model_file(folder: Path) -> Path | None:
    for sub, suffix in (("glTF-Binary", ".glb"), ("glTF", ".gltf")):
        found = sorted((folder / sub).glob(f"*{suffix}")) if (folder / sub).is_dir() else []
        if found:
            return found[0]
    return None


def missing_files(path: Path) -> list[str]:
    """The buffers and pictures a .gltf names that are not beside it (a checkout without its large files)."""
    if path.suffix != ".gltf":
        return []
    import json
    from urllib.parse import unquote

    doc = json.loads(path.read_text(encoding="utf-8"))
    uris = [item.get("uri") for key in ("buffers", "images") for item in doc.get(key, [])]
    return [u for u in uris if u and not u.startswith("data:") and not (path.parent / unquote(u)).is_file()]


def screenshot(folder: Path) -> Image.Image | None:
    for name in ("screenshot.png", "screenshot.jpg", "screenshot.gif"):
        path = folder / "screenshot" / name
        if path.is_file():
            with Image.open(path) as im:
                return im.convert("RGB")
    return None


def fit(image: Image.Image) -> Image.Image:
    image = image.copy()
    image.thumbnail((CELL, CELL))
    tile = Image.new("RGB", (CELL, CELL), (40, 40, 40))
    tile.paste(image, ((CELL - image.width) // 2, (CELL - image.height) // 2))
    return tile


def text_tile(message: str) -> Image.Image:
    tile = Image.new("RGB", (CELL, CELL), (70, 20, 20))
    ImageDraw.Draw(tile).multiline_text((6, 6), "\n".join(textwrap.wrap(message, 26)[:11]), fill=(255, 230, 230))
    return tile


def render(renderer: Renderer, path: Path) -> Image.Image:
    scene = Scene.from_mesh(path)
    assert scene.srgb, "a glTF file renders with sRGB output by default"
    scene = scene.replace(render=dataclasses.replace(scene.render, width=2 * CELL, height=2 * CELL))
    return Image.fromarray(renderer.render_image(scene, "phong")).resize((CELL, CELL), Image.LANCZOS)


def cell(renderer: Renderer, folder: Path, verdict: tuple[str, str] | None = None) -> Image.Image:
    kind = verdict[0] if verdict else None
    out = Image.new("RGB", (2 * CELL, CELL + HEADER), COLOURS[kind])
    shot = screenshot(folder)
    out.paste(fit(shot) if shot is not None else text_tile("no screenshot"), (0, HEADER))
    path = model_file(folder)
    try:
        ours = render(renderer, path) if path is not None else text_tile("no .glb or .gltf")
    except ShadeviewError as exc:
        ours = text_tile(str(exc).splitlines()[0].split(": ", 1)[-1])
    out.paste(ours, (CELL, HEADER))
    label = folder.name if kind is None else f"{folder.name}: {kind}"
    if kind == "wrong":
        label += f" ({verdict[1].split(':')[0].split(';')[0]})"
    ImageDraw.Draw(out).text((4, 3), label[:52], fill=(0, 0, 0))
    return out


def table(names: list[str], verdicts: dict[str, tuple[str, str]]) -> str:
    """The verdicts of the models drawn, as Markdown: the counts, then one row a model."""
    judged = [verdicts[n] for n in names if n in verdicts]
    right = sum(1 for v in judged if v[0] == "right")
    lines = [f"{right} of {len(names)} models right, {len(judged) - right} wrong, {len(names) - len(judged)} not judged.",
             "", "| model | verdict | what differs |", "|---|---|---|"]
    for n in names:
        kind, differs = verdicts.get(n, ("not judged", ""))
        lines.append(f"| {n} | {kind} | {differs.replace('|', '/')} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("models", type=Path, help="a folder of Khronos sample models (NAME/glTF-Binary, NAME/screenshot)")
    p.add_argument("-o", "--output", type=Path, required=True, help="the PNG to write")
    p.add_argument("--only", help="comma-separated model names (default: every folder that holds a model)")
    p.add_argument("--verdicts", type=Path, default=VERDICTS, help="the TOML of verdicts (default: %(default)s)")
    p.add_argument("--table", type=Path, help="also write the verdicts and their counts as Markdown here")
    args = p.parse_args(argv)
    if not args.models.is_dir():
        print(f"gltf_gallery: {args.models}: not a folder", file=sys.stderr)
        return 2
    verdicts = read_verdicts(args.verdicts) if args.verdicts.is_file() else {}
    names = args.only.split(",") if args.only else sorted(d.name for d in args.models.iterdir() if d.is_dir())
    folders = [args.models / n for n in names if (args.models / n).is_dir()]
    missing = [f.name for f in folders if model_file(f) is None]
    if missing:  # a checkout without its large files (Git LFS) has the folder but not the model
        print(f"gltf_gallery: no .glb or .gltf in {', '.join(missing)}: left out", file=sys.stderr)
    folders = [f for f in folders if model_file(f) is not None]
    partial = [f.name for f in folders if missing_files(model_file(f))]
    if partial:  # a model drawn without its pictures would be judged on what the checkout lacks
        print(f"gltf_gallery: files missing from {', '.join(partial)}: left out", file=sys.stderr)
    folders = [f for f in folders if not missing_files(model_file(f))]
    if not folders:
        print(f"gltf_gallery: no model folders in {args.models}", file=sys.stderr)
        return 2
    cells = []
    with Renderer() as renderer:
        for i, folder in enumerate(folders):
            print(f"gltf_gallery: {i + 1}/{len(folders)} {folder.name}", file=sys.stderr, flush=True)
            cells.append(cell(renderer, folder, verdicts.get(folder.name)))
    columns = min(COLUMNS, len(cells))
    rows = (len(cells) + columns - 1) // columns
    w, h = cells[0].size
    sheet = Image.new("RGB", (columns * (w + 6), rows * (h + 6)), (255, 255, 255))
    for i, c in enumerate(cells):
        sheet.paste(c, ((i % columns) * (w + 6), (i // columns) * (h + 6)))
    if args.output.suffix.lower() in (".jpg", ".jpeg"):  # 80-odd models: a PNG of the sheet is several MB
        atomic_write(str(args.output), lambda fh: sheet.save(fh, format="JPEG", quality=90))
    else:
        write_image(str(args.output), np.asarray(sheet))
    names = [f.name for f in folders]
    if args.table is not None:
        text = table(names, verdicts)
        atomic_write(str(args.table), lambda fh: fh.write(text.encode("utf-8")))
    print(f"gltf_gallery: wrote {args.output} ({len(cells)} models; {table(names, verdicts).splitlines()[0]})",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
