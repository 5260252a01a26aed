"""The README's set-up commands are the ones CI runs, and they name real files."""

from __future__ import annotations

import re

from conftest import ROOT


def _commands():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```bash\n(.+?)\n```", text)


def test_ci_runs_the_readme_test_command_verbatim():
    commands = _commands()
    assert len(commands) >= 2
    test_cmd = commands[1]
    assert "pytest" in test_cmd
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert ci[-1] == test_cmd


def test_the_demo_command_names_files_that_exist():
    demo = _commands()[0]
    assert "shadeview render" in demo
    for token in demo.split():
        if token.startswith(("meshes/", "benchmarks/")):
            assert (ROOT / token).exists(), token
