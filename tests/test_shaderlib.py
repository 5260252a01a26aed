"""The GLSL include resolver as plain text, no GL; and the shipped chunks standing on their own (with GL where
a permuted or printed program must compile)."""

from __future__ import annotations

import random
import re

import pytest

from shadeview import ShaderError
from shadeview.cli import main
from shadeview.gpu.shaderlib import LINE_STRIDE, assemble, shader_dir

ONCE = "#pragma once\n"
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$', re.M)


def _reader(files):
    def read(name):
        if name not in files:
            raise FileNotFoundError(name)
        return files[name]

    return read


def _shipped():
    return {p.name: p.read_text() for p in shader_dir().iterdir() if p.suffix in (".vert", ".frag", ".glsl")}


def _entries():
    return sorted(n for n in _shipped() if not n.endswith(".glsl"))


def test_includes_defines_and_line_directives():
    files = {
        "main.vert": "#version 330 core\n// a comment\n#include \"a.glsl\"\nvoid main() {}\n",
        "a.glsl": ONCE + "float a() { return 1.0; }\n#include \"b.glsl\"\nfloat a2;\n",
        "b.glsl": ONCE + "float b;\n",
    }
    src = assemble("main.vert", {"NUM_X": 3, "FLAG": True}, read=_reader(files))
    lines = src.text.splitlines()
    assert lines[0] == "#version 330 core"
    assert lines[1:4] == ["#define VERTEX_SHADER 1", "#define NUM_X 3", "#define FLAG 1"]
    # Each chunk once, after the chunks it includes; every line keeps its number (dropped lines are comments).
    assert src.files == ["main.vert", "b.glsl", "a.glsl"]
    assert lines.index("float b;") < lines.index("float a() { return 1.0; }")
    assert lines[lines.index("float b;") - 2] == f"#line {1 * LINE_STRIDE + 1} 1"
    assert lines[lines.index("float a2;") - 4] == f"#line {2 * LINE_STRIDE + 1} 2"
    assert lines[lines.index("void main() {}") - 2] == f"#line {0 * LINE_STRIDE + 3} 0"
    assert not INCLUDE.search(src.text) and "#include" not in src.text  # moderngl expands even a commented one


def test_a_chunk_included_twice_is_emitted_once():
    files = {"m.frag": "#version 330\n#include \"a.glsl\"\n#include \"b.glsl\"\n",
             "a.glsl": ONCE + "#include \"c.glsl\"\nfloat a;\n", "b.glsl": ONCE + "#include \"c.glsl\"\nfloat b;\n",
             "c.glsl": ONCE + "float c;\n"}
    src = assemble("m.frag", read=_reader(files))
    assert src.text.count("float c;") == 1 and src.files == ["m.frag", "c.glsl", "a.glsl", "b.glsl"]
    assert "#define FRAGMENT_SHADER 1" in src.text


def test_compiler_log_maps_back_to_files():
    files = {"m.frag": "#version 330 core\n#include \"x.glsl\"\n", "x.glsl": ONCE + "oops\n"}
    src = assemble("m.frag", read=_reader(files))
    assert src.describe_log(f"0:{LINE_STRIDE + 2}(3): error: syntax") == "x.glsl:2: error: syntax"
    assert src.describe_log("0(2) : error C0000") == "m.frag:2 : error C0000"


def test_cycle_reports_the_chain():
    files = {"m.vert": "#version 330\n#include \"a.glsl\"\n", "a.glsl": ONCE + "#include \"b.glsl\"\n",
             "b.glsl": ONCE + "#include \"a.glsl\"\n"}
    with pytest.raises(ShaderError, match=r"circular #include: m.vert -> a.glsl -> b.glsl -> a.glsl"):
        assemble("m.vert", read=_reader(files))


def test_missing_include_missing_guard_and_missing_version():
    with pytest.raises(ShaderError, match=r'm.vert:2: #include "nope.glsl": no such file'):
        assemble("m.vert", read=_reader({"m.vert": "#version 330\n#include \"nope.glsl\"\n"}))
    with pytest.raises(ShaderError, match="a.glsl: a chunk must say #pragma once"):
        assemble("m.vert", read=_reader({"m.vert": "#version 330\n#include \"a.glsl\"\n", "a.glsl": "float a;\n"}))
    with pytest.raises(ShaderError, match="first line must be #version"):
        assemble("m.vert", read=_reader({"m.vert": "// hello\n#version 330\n"}))


def test_every_shipped_program_assembles_and_each_file_documents_itself():
    for name, text in _shipped().items():
        if not name.endswith(".glsl"):
            assert "#include" not in assemble(name).text
        body = text.split("\n", 1)[1] if text.startswith("#version") else text
        assert body.lstrip().startswith("//"), f"{name} should open with a comment saying what it provides"


def test_every_chunk_has_its_guard_and_a_name_saying_its_stage():
    """A chunk says `#pragma once` as its first line of code; `_vert` chunks serve vertex programs alone,
    `_frag` ones fragment programs alone, `_pars` ones either stage (README, "Shader chunks")."""
    texts = _shipped()
    for name, text in texts.items():
        if not name.endswith(".glsl"):
            continue
        assert re.fullmatch(r"[a-z0-9]+(_[a-z0-9]+)*_(vert|frag|pars)\.glsl", name), name
        code = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("//")]
        assert code[0] == "#pragma once", name
        assert "#pragma once" not in text.split("#pragma once", 1)[1], name
    for entry in _entries():
        for chunk in assemble(entry).files[1:]:
            stage = chunk.rsplit("_", 1)[1].split(".")[0]
            assert stage == "pars" or entry.endswith("." + stage), (entry, chunk)


def _permuted_reader(seed: int):
    """The shipped files with every file's #include lines shuffled among their own places."""
    rng = random.Random(seed)
    texts = _shipped()

    def read(name):
        lines = texts[name].splitlines()
        at = [i for i, line in enumerate(lines) if INCLUDE.match(line)]
        moved = [lines[i] for i in at]
        rng.shuffle(moved)
        for i, line in zip(at, moved):
            lines[i] = line
        return "\n".join(lines) + "\n"

    return read


DEFINES = {"NUM_DIR_LIGHTS": 1, "NUM_POINT_LIGHTS": 1, "HAS_SPECULAR": 1, "TWO_SIDED": 1, "HAS_TEXTURE": 1,
           "HAS_NORMAL_MAP": 1, "HAS_EMISSION": 1, "ALPHA_MASK": 1, "DIR_SHADOWS": 1, "NUM_SHADOW_VIEWS": 1}


@pytest.mark.parametrize("entry", _entries())
def test_any_include_order_assembles_the_same_text(entry):
    want = assemble(entry, DEFINES)
    for seed in range(6):
        got = assemble(entry, DEFINES, read=_permuted_reader(seed))
        assert got.text == want.text and got.files == want.files, (entry, seed)


PAIRS = [("flat.vert", "flat.frag"), ("gouraud.vert", "gouraud.frag"), ("phong.vert", "phong.frag"),
         ("phong.vert", "probe.frag"), ("phong.vert", "shadow_mask.frag"), ("buffers.vert", "buffers.frag"),
         ("buffers.vert", "face_id.frag"), ("shadow.vert", "shadow.frag"), ("phong.vert", "generic.frag"),
         ("unlit.vert", "unlit.frag"), ("hud.vert", "hud.frag")]


def test_the_pairs_cover_every_entry():
    assert sorted({name for pair in PAIRS for name in pair}) == _entries()


@pytest.mark.parametrize("defines", [{}, DEFINES], ids=["defaults", "features"])
def test_permuted_programs_compile(egl_renderer, defines):
    with egl_renderer.current():
        for vert, frag in PAIRS:
            if defines and frag == "generic.frag":  # the benchmark's loop declares every light uniform itself
                continue
            texts = [assemble(name, defines, read=_permuted_reader(7)).text for name in (vert, frag)]
            egl_renderer.ctx.program(vertex_shader=texts[0], fragment_shader=texts[1]).release()


def _shader_command(capsys, *args) -> tuple[int, str, str]:
    try:
        code = main(["shader", *args])
    except SystemExit as exc:  # argparse's refusals
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _listed_files(text: str) -> list[str]:
    return re.findall(r"^// source \d+: (\S+)$", text, re.M)


def _check_line_map(text: str, files: list[str]) -> None:
    """Each `#line N*STRIDE+k N` is followed by line k of source N (an include or guard line as its comment)."""
    lines = text.splitlines()
    for i, line in enumerate(lines[:-1]):
        m = re.fullmatch(r"#line (\d+) (\d+)", line)
        if not m or lines[i + 1].startswith("#line"):
            continue
        number, k = divmod(int(m.group(1)), LINE_STRIDE)
        assert number == int(m.group(2))
        want = (shader_dir() / files[number]).read_text().splitlines()[k - 1]
        if INCLUDE.match(want) or want.strip() == "#pragma once":
            assert lines[i + 1].startswith(("// include", "// pragma once")), (files[number], k)
        else:
            assert lines[i + 1] == want, (files[number], k)


def test_the_shader_command_prints_a_program_that_compiles_with_its_line_map(egl_renderer, capsys):
    flags = ["--define", "NUM_DIR_LIGHTS=2", "--define", "HAS_SPECULAR=1", "--define", "TWO_SIDED=1"]
    code, frag, err = _shader_command(capsys, "phong", *flags)
    assert code == 0 and not err
    code, vert, _ = _shader_command(capsys, "phong", "--stage", "vertex", *flags)
    assert code == 0
    assert frag.splitlines()[0] == "#version 330 core" and "#define NUM_DIR_LIGHTS 2" in frag
    with egl_renderer.current():
        prog = egl_renderer.ctx.program(vertex_shader=vert, fragment_shader=frag)
        assert "u_dir_L" in set(prog)
        prog.release()
    for text, entry in ((frag, "phong.frag"), (vert, "phong.vert")):
        files = _listed_files(text)
        assert files == assemble(entry).files and "surface_frag.glsl" in _listed_files(frag)
        _check_line_map(text, files)
    assert _shader_command(capsys, "phong.frag", *flags)[1] == frag
    code, mask, _ = _shader_command(capsys, "shadow_mask.frag")
    assert code == 0 and _listed_files(mask) == assemble("shadow_mask.frag").files
    _check_line_map(mask, _listed_files(mask))


@pytest.mark.parametrize("args", [["nope.frag"], ["lit_pars.glsl"], ["../phong.frag"],
                                  ["phong.frag", "--stage", "vertex"], ["phong", "--stage", "geometry"],
                                  ["phong", "--define", "NUM_DIR_LIGHTS"], ["phong", "--define", "2X=1"],
                                  ["phong", "--define", "A=1 2"]])
def test_the_shader_command_refuses_bad_input_in_one_line(capsys, args):
    code, out, err = _shader_command(capsys, *args)
    assert code == 2 and not out
    assert len(err.strip().splitlines()) == 1 and "error" in err, err


def test_the_illumination_function_is_written_once():
    texts = _shipped()
    defining = [n for n, t in texts.items() if "vec3 illuminate(" in t]
    assert defining == ["illumination_pars.glsl"]
    callers = sorted(n for n, t in texts.items() if "illuminate(" in t and n != "illumination_pars.glsl")
    assert callers == ["lit_vert.glsl", "phong.frag"]  # lit_vert.glsl: flat and Gouraud, before rasterisation
    assert all("light_vertex(" in texts[n] for n in ("flat.vert", "gouraud.vert"))


def test_the_per_pixel_normal_and_its_two_sided_turn_are_written_once():
    texts = _shipped()
    assert sorted(n for n, t in texts.items() if "gl_FrontFacing) N = -N" in t) == ["surface_frag.glsl"]
    assert sorted(n for n, t in texts.items() if "mapped_normal(unit_normal(" in t) == ["surface_frag.glsl"]
    for entry in ("phong.frag", "probe.frag", "shadow_mask.frag"):
        assert "surface_frag.glsl" in assemble(entry).files


def _code(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("//")]


def test_flat_and_gouraud_differ_only_where_they_really_differ():
    """The fragment programs differ in the interpolation qualifier alone; the vertex programs in it, the
    point lit and the normal read; every default and varying block is in the shared includes."""
    text = {name: (shader_dir() / name).read_text() for name in ("flat.vert", "gouraud.vert", "flat.frag", "gouraud.frag")}
    flat, gouraud = _code(text["flat.frag"]), _code(text["gouraud.frag"])
    assert [a for a, b in zip(flat, gouraud) if a != b] == ["#define LIT_INTERPOLATION flat"] and len(flat) == len(gouraud)
    flat, gouraud = _code(text["flat.vert"]), _code(text["gouraud.vert"])
    # 2 defines, 2 calls, 3 attributes, 2 material-map reads (centroid or vertex UVs), and flat's two centroid
    # UV attributes with their #if/#endif (the set counts the repeated #endif once)
    assert len(set(flat) ^ set(gouraud)) <= 12, set(flat) ^ set(gouraud)
    for name, body in text.items():
        assert "#ifndef TWO_SIDED" not in body and " v_intensity" not in body, name
    owners = sorted(p.name for p in shader_dir().iterdir() if "#ifndef TWO_SIDED" in p.read_text())
    assert owners == ["sides_pars.glsl"]
