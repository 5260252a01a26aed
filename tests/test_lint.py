"""ruff, configured in pyproject.toml, passes on the whole repository: a lint failure fails the suite and CI."""

from __future__ import annotations

import shutil
import subprocess

from conftest import ROOT, require


def test_ruff_finds_nothing():
    ruff = shutil.which("ruff")
    require(ruff is not None, "needs ruff (the test extra installs it)")
    r = subprocess.run([ruff, "check", "--no-cache", str(ROOT)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-1000:]
