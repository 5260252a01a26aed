"""The Khronos glTF sample models, each beside its own screenshot, in one picture.

    python benchmarks/gltf_gallery.py MODELS_DIR -o benchmarks/gltf_gallery.png

MODELS_DIR holds the sample models as the Khronos repositories lay them out:
``NAME/glTF-Binary/NAME.glb`` (or ``NAME/glTF/NAME.gltf``) and ``NAME/screenshot/screenshot.png``
(or ``.jpg``). Nothing is downloaded: point it at a checkout. Each model is rendered by
``shadeview render``'s path (the file's own framing, the default lights, Phong shading, the file's
camera where it has one would be a later step) under the default colour management, which for a glTF
file is a linear workflow with sRGB output, as the screenshots are; the screenshots use image-based
lighting, so tone and highlights differ from any classic-model render, while parts, colours at full
light, textures, cut-outs and which faces show must not. A model shadeview refuses shows its
one-line reason instead of a picture.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import textwrap
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from shadeview import Renderer, Scene, ShadeviewError
from shadeview.io.writers import write_image

CELL = 160  # pixels a side of each tile
COLUMNS = 4  # models a row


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


def cell(renderer: Renderer, folder: Path) -> Image.Image:
    out = Image.new("RGB", (2 * CELL, CELL + 18), (255, 255, 255))
    shot = screenshot(folder)
    out.paste(fit(shot) if shot is not None else text_tile("no screenshot"), (0, 18))
    path = model_file(folder)
    try:
        ours = render(renderer, path) if path is not None else text_tile("no .glb or .gltf")
    except ShadeviewError as exc:
        ours = text_tile(str(exc).splitlines()[0].split(": ", 1)[-1])
    out.paste(ours, (CELL, 18))
    ImageDraw.Draw(out).text((4, 3), folder.name, fill=(0, 0, 0))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("models", type=Path, help="a folder of Khronos sample models (NAME/glTF-Binary, NAME/screenshot)")
    p.add_argument("-o", "--output", type=Path, required=True, help="the PNG to write")
    p.add_argument("--only", help="comma-separated model names (default: every folder that holds a model)")
    args = p.parse_args(argv)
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
            cells.append(cell(renderer, folder))
    rows = (len(cells) + COLUMNS - 1) // COLUMNS
    w, h = cells[0].size
    sheet = Image.new("RGB", (COLUMNS * (w + 6), rows * (h + 6)), (255, 255, 255))
    for i, c in enumerate(cells):
        sheet.paste(c, ((i % COLUMNS) * (w + 6), (i // COLUMNS) * (h + 6)))
    write_image(str(args.output), np.asarray(sheet))
    print(f"gltf_gallery: wrote {args.output} ({len(cells)} models)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
