"""The command line a new user meets first: --version, a bare `shadeview`, and defaults in each --help."""

from __future__ import annotations

import subprocess
import sys

import pytest

import shadeview


def _run(*args):
    return subprocess.run([sys.executable, "-m", "shadeview", *args], capture_output=True, text=True, timeout=60)


def test_version():
    r = _run("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"shadeview {shadeview.__version__}"


def test_a_bare_shadeview_prints_the_usage_and_every_subcommand():
    r = _run()
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.startswith("usage: shadeview")
    for command in ("render", "view", "serve", "bench", "batch", "doctor"):
        assert f"    {command} " in r.stderr, command
    assert "COMMAND --help" in r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("command, defaults", [
    ("render", ["512x512 for a mesh file", "phong for a mesh file", "default auto", "default 60"]),
    ("view", ["default 960x720", "phong for a mesh file", "default auto"]),
    ("serve", ["default 127.0.0.1", "default 8765", "default 960x540", "phong for a mesh file", "default auto"]),
    ("bench", ["default bench-results", "default 30, quick 5", "512x512 and 1920x1080", "default auto"]),
    ("batch", ["default: the core count", "default local", "default auto"]),
])
def test_each_subcommand_help_states_its_defaults(command, defaults):
    r = _run(command, "--help")
    assert r.returncode == 0
    text = " ".join(r.stdout.split())  # argparse wraps lines wherever the terminal's width puts them
    for d in defaults:
        assert d in text, (command, d)
