"""benchmarks/gltf_gallery.py on a folder of sample models the test writes: each model beside its screenshot
under its verdict's colour, a model whose files are missing left out by name, the verdicts' counts in the
Markdown table; and the stored verdicts name every model of the stored table, each wrong one with its cause."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from gltf_files import square_file

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("gltf_gallery", ROOT / "benchmarks" / "gltf_gallery.py")
gallery = importlib.util.module_from_spec(spec)
spec.loader.exec_module(gallery)


def _model(root: Path, name: str, colour, binary=True, screenshot=True) -> Path:
    g = square_file()
    g.material(pbrMetallicRoughness={"baseColorFactor": [*colour, 1.0], "metallicFactor": 0.0})
    g.doc["meshes"][0]["primitives"][0]["material"] = 0
    folder = root / name / ("glTF-Binary" if binary else "glTF")
    folder.mkdir(parents=True)
    path = g.write_glb(folder / f"{name}.glb") if binary else g.write_gltf(folder / f"{name}.gltf")
    if screenshot:
        (root / name / "screenshot").mkdir()
        Image.new("RGB", (40, 30), tuple(int(255 * c) for c in colour)).save(root / name / "screenshot" / "screenshot.png")
    return Path(path)


def test_each_model_sits_beside_its_screenshot_under_its_verdict(tmp_path, capsys):
    models = tmp_path / "Models"
    _model(models, "Red", (1.0, 0.0, 0.0))
    _model(models, "Blue", (0.0, 0.0, 1.0), binary=False)
    _model(models, "Plain", (0.5, 0.5, 0.5), screenshot=False)
    partial = _model(models, "Partial", (0.0, 1.0, 0.0), binary=False)
    doc = json.loads(partial.read_text())
    doc["images"] = [{"uri": "absent.png"}]  # a checkout without its large files
    partial.write_text(json.dumps(doc))
    verdicts = tmp_path / "verdicts.toml"
    verdicts.write_text('Red = ["right", ""]\nBlue = ["wrong", "blue: a cause stated"]\n')
    out, md = tmp_path / "g.png", tmp_path / "g.md"
    assert gallery.main([str(models), "-o", str(out), "--verdicts", str(verdicts), "--table", str(md)]) == 0
    assert "files missing from Partial: left out" in capsys.readouterr().err
    sheet = np.asarray(Image.open(out).convert("RGB")).astype(int)
    w, h = 2 * gallery.CELL + 6, gallery.CELL + gallery.HEADER + 6
    assert sheet.shape[:2] == (h, 3 * w)  # Blue, Plain, Red in one row; Partial left out
    for column, (name, kind) in enumerate((("Blue", "wrong"), ("Plain", None), ("Red", "right"))):
        header = sheet[2, column * w + 2 * gallery.CELL - 4]
        assert tuple(header) == gallery.COLOURS[kind], name
    left, right = sheet[gallery.HEADER + gallery.CELL // 2, 2 * w + gallery.CELL // 2], sheet[
        gallery.HEADER + gallery.CELL // 2, 2 * w + gallery.CELL + gallery.CELL // 2]
    assert tuple(left) == (255, 0, 0)  # Red's screenshot, left
    assert right[0] > 100 and right[0] > 4 * max(right[1], right[2])  # Red's render, right: lit red
    assert "no screenshot" not in md.read_text()
    text = md.read_text()
    assert text.startswith("1 of 3 models right, 1 wrong, 1 not judged.")
    assert "| Blue | wrong | blue: a cause stated |" in text and "| Plain | not judged |  |" in text


def test_bad_verdicts_and_folders_are_one_line(tmp_path, capsys):
    models = tmp_path / "Models"
    _model(models, "Red", (1.0, 0.0, 0.0))
    bad = tmp_path / "bad.toml"
    bad.write_text('Red = ["wrong", ""]\n')  # a wrong one must name its cause
    with pytest.raises(SystemExit, match="a wrong one names its cause"):
        gallery.main([str(models), "-o", str(tmp_path / "g.png"), "--verdicts", str(bad)])
    assert gallery.main([str(tmp_path / "nowhere"), "-o", str(tmp_path / "g.png")]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert not (tmp_path / "g.png").exists()


def test_the_stored_verdicts_judge_every_model_of_the_stored_table_and_its_counts_hold():
    verdicts = gallery.read_verdicts(gallery.VERDICTS)
    text = (ROOT / "benchmarks" / "gltf_gallery.md").read_text(encoding="utf-8")
    rows = [line.split(" | ") for line in text.splitlines() if line.startswith("| ") and "---" not in line][1:]
    names = [r[0][2:] for r in rows]
    assert names and set(names) <= set(verdicts), set(names) - set(verdicts)
    assert gallery.table(names, verdicts) == text  # the stored table is the verdicts file's, not edited apart
