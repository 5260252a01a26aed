"""Every writer is atomic: with the disk made to fail part-way through a file
(a real RLIMIT_FSIZE on the process, so each write past the limit fails with
EFBIG as on a full disk), the command exits non-zero with one line, the file
that was there before is intact, and no partial file is left behind."""

from __future__ import annotations

import io
import json
import resource
import signal
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from conftest import ROOT

TORUS = ROOT / "meshes" / "torus-48x24.obj"
LIMIT = 1500  # bytes: smaller than any output below


def _limited(limit):
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG instead of death, like a full disk's ENOSPC
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def _run(*args, cwd, limit=None):
    return subprocess.run([sys.executable, "-m", "shadeview", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=300, preexec_fn=_limited(limit) if limit else None)


def _complete(path) -> bool:
    """Whether ``path`` is a whole file of its kind (decodes to the end)."""
    data = path.read_bytes()
    try:
        if path.suffix == ".npy":
            np.load(io.BytesIO(data))
        elif path.suffix in (".png", ".gif", ".webp"):
            with Image.open(io.BytesIO(data)) as im:
                for i in range(getattr(im, "n_frames", 1)):
                    im.seek(i)
                    im.load()
        elif path.suffix in (".json", ".jsonl"):
            for line in data.decode().splitlines():
                if line:  # an index of no finished job is one empty line
                    json.loads(line)
        return True
    except Exception:
        return False


def _no_partials(folder):
    leftovers = [p.name for p in folder.rglob("*") if p.name.startswith(".shadeview-") or p.suffix == ".part"]
    assert not leftovers, leftovers


@pytest.mark.parametrize("name, extra", [
    ("out.png", ()), ("out.npy", ()), ("strip.png", ("--compare",)),
    ("spin.gif", ("--turntable", "3")), ("spin.webp", ("--turntable", "3")), ("spin.png", ("--turntable", "3")),
])
def test_a_write_that_fails_part_way_leaves_the_old_file_intact(tmp_path, name, extra):
    first = _run("render", TORUS, "-o", name, "--size", "200x160", *extra, cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    target = tmp_path / name
    old = target.read_bytes()
    assert len(old) > LIMIT and _complete(target)
    # A different picture (another model, another size), written under the limit.
    again = _run("render", TORUS, "-o", name, "--size", "240x200", "--shading", "flat", *extra, cwd=tmp_path,
                 limit=LIMIT)
    assert again.returncode != 0
    errors = [line for line in again.stderr.splitlines() if "error" in line]  # turntables also print progress
    assert len(errors) == 1 and name in errors[0] and "Traceback" not in again.stderr, again.stderr
    assert target.read_bytes() == old
    _no_partials(tmp_path)


def test_a_batch_whose_writes_fail_keeps_every_file_whole(tmp_path):
    (tmp_path / "scene.toml").write_text(f'[mesh]\npath = "{TORUS}"\n[render]\nwidth = 64\nheight = 48\n')
    (tmp_path / "batch.toml").write_text('scene = "scene.toml"\nout = "renders/"\noutputs = ["color", "depth"]\n'
                                         '[sweep]\nshading = ["flat", "phong"]\norbit = { count = 2, elevation = 20 }\n')
    first = _run("batch", "batch.toml", "--workers", "1", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    out = tmp_path / "renders"
    before = {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert len(before) >= 9 and all(_complete(p) for p in out.rglob("*") if p.is_file())
    # A changed scene: every job renders again, now on a disk that fails part-way.
    (tmp_path / "scene.toml").write_text(f'[mesh]\npath = "{TORUS}"\n[render]\nwidth = 320\nheight = 240\n')
    again = _run("batch", "batch.toml", "--workers", "1", cwd=tmp_path, limit=LIMIT)
    assert again.returncode != 0, again.stderr
    assert "Traceback" not in again.stderr
    kept = 0
    for p in out.rglob("*"):
        if p.is_file():
            assert _complete(p), f"{p.name} is a partial file"
            kept += p.read_bytes() == before.get(p.name)
    images = [p for p in out.rglob("*") if p.suffix in (".png", ".npy")]
    assert kept >= len(images), "the failed writes should have left the old images in place"
    _no_partials(tmp_path)
