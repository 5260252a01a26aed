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


def test_every_relative_link_and_picture_exists():
    for doc in (ROOT / "README.md", ROOT / "benchmarks" / "README.md"):
        for target in re.findall(r"\]\(([^)#]+)\)", doc.read_text()):
            if "://" not in target:
                assert (doc.parent / target).exists(), f"{doc.name} links to missing {target}"


def test_the_module_table_names_real_files():
    text = (ROOT / "README.md").read_text()
    table = text[text.index("## How it is built"):text.index("Each program is specialised")]
    for cell in re.findall(r"`([^`]+)`", table):
        for name in (n.strip() for n in cell.split(",")):
            if name.startswith(("shadeview/", "shaders/")):
                folder = ROOT / name.rsplit("/", 1)[0]
                stem = name.rsplit("/", 1)[1]
                assert list(folder.glob(stem.replace("*", "*"))), name


def test_the_mutation_table_lists_every_mutant():
    import mutation

    text = (ROOT / "README.md").read_text()
    for m in mutation.MUTANTS:
        assert f"| {m.name} |" in text, m.name
