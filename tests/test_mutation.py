"""The mutation check as part of the suite: every planted bug of tests/mutation.py
must fail the repository's tests. About nine minutes on two cores;
SHADEVIEW_SKIP_MUTATION=1 skips it for a quick local run, except under
SHADEVIEW_TEST_STRICT=1 (CI), where it always runs."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from conftest import ROOT, STRICT


def test_no_planted_bug_survives_the_suite():
    if os.environ.get("SHADEVIEW_SKIP_MUTATION") == "1" and not STRICT:
        pytest.skip("SHADEVIEW_SKIP_MUTATION=1")
    r = subprocess.run([sys.executable, str(ROOT / "tests" / "mutation.py")], cwd=ROOT, capture_output=True,
                       text=True, timeout=1800)
    assert r.returncode == 0, r.stdout[-6000:] + r.stderr[-2000:]
    assert " 0 of " not in r.stdout and "mutants caught" in r.stdout, r.stdout
