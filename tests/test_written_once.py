"""The illumination model is written once: every GLSL source of the package,
shipped or benchmark-only, and every shader embedded in its Python, takes the
formula's pieces from shaders/illumination_pars.glsl instead of restating them; the other illumination
models (Blinn–Phong's half vector, glTF's BRDF) live in its one chunk shaders/brdf_pars.glsl.

benchmarks/frame_time.py's bare programs are exempt on purpose: they are the
hand-written peer a user would write, timed against shadeview, like pyrender."""

from __future__ import annotations

from conftest import ROOT

# Text that only the one copy of the model may hold: the reflection vector,
# N·L, the cone's smooth edge, the floored attenuation divide, the 0^0 rule.
MARKERS = ("2.0 * ndotl * N - L", "reflect(", "dot(N, L)", "smoothstep(", "max(denom", "float phong_power(",
           # the half vector, Trowbridge–Reitz's denominator, the Smith visibility's root
           "L + V", "a2 * nl / (t * t", "sqrt(a2 + b * ")
HOMES = {"shaders/illumination_pars.glsl", "shaders/brdf_pars.glsl"}
GLSL = (".glsl", ".vert", ".frag", ".geom")


def _sources():
    for folder in (ROOT / "shaders", ROOT / "shadeview"):
        for path in folder.rglob("*"):
            if path.suffix in GLSL:
                yield path, path.read_text()
            elif path.suffix == ".py" and "#version" in (text := path.read_text()):
                yield path, text


def test_the_formula_lives_only_in_illumination_glsl():
    holders = {m: sorted(str(p.relative_to(ROOT)) for p, text in _sources() if m in text) for m in MARKERS}
    for marker, files in holders.items():
        assert set(files) <= HOMES, (marker, files)
    assert all(holders[m] for m in MARKERS if m != "reflect("), "the markers no longer match the model's text"


def test_every_lit_program_includes_it():
    from shadeview.gpu.shaderlib import assemble

    for name in ("flat.vert", "gouraud.vert", "phong.frag", "generic.frag"):  # directly or through lit_vert.glsl
        assert "illumination_pars.glsl" in assemble(name, root=ROOT / "shaders").files, name
    assert not list((ROOT / "shadeview").rglob("*.frag")), "GLSL belongs in shaders/"
