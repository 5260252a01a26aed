"""`shadeview bench --quick` at tiny sizes writes every output, well formed. No timing assertions."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys

import numpy as np
from PIL import Image


def test_quick_bench_writes_every_output(tmp_path):
    out = tmp_path / "bench"
    r = subprocess.run([sys.executable, "-m", "shadeview", "bench", "--quick", "--size", "48x40", "--frames", "2",
                        "-o", str(out)], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "bench: wrote" in r.stderr  # progress goes to stderr
    data = json.loads((out / "bench.json").read_text())
    rows = data["rows"]
    assert {row["shading"] for row in rows} == {"flat", "gouraud", "phong"}
    assert {row["mesh"] for row in rows} == {"icosphere", "uvsphere"}
    for row in rows:
        for key in ("faces", "width", "height", "frame_median_ms", "first_frame_ms", "rmse", "p99", "max", "silhouette"):
            assert np.isfinite(row[key]), key
        assert (row["width"], row["height"]) == (48, 40)
        assert 0 <= row["rmse"] <= row["max"] <= 1 and 0 <= row["silhouette"] <= 1
    with open(out / "bench.csv") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == len(rows) and "rmse" in table[0]
    assert Image.open(out / "error_vs_time.png").size[0] > 400
    assert Image.open(out / "highlight_strip.png").size[0] >= 4 * 40
    summary = (out / "summary.md").read_text()
    assert "Gouraud on a finer mesh" in summary and "What skipping saves" in summary
    assert "RMSE and 99th-percentile" in summary
    assert {s["skip"] for s in data["skips"]} >= {"light loop: one directional", "back-face culling (closed mesh)"}
    for s in data["skips"]:
        assert s["max_pixel_difference"] < 1e-3, s  # every twin draws the same picture
    assert data["host"] and all(h["normals_ms"] > 0 for h in data["host"])
    assert not [p for p in os.listdir(out) if p.startswith(".shadeview-")]


def test_bench_rejects_bad_arguments(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for args, message in ((["-o", str(blocker)], "is not a folder"), (["--frames", "0"], "--frames"),
                          (["--bunny", str(tmp_path / "nope.obj")], "no such file")):
        r = subprocess.run([sys.executable, "-m", "shadeview", "bench", "--quick", *args], capture_output=True,
                           text=True, timeout=120, cwd=tmp_path)
        assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr, r.stderr
