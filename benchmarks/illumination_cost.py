"""What each illumination model costs: phong, blinn and pbr × flat, Gouraud and Phong shading.

    python benchmarks/illumination_cost.py -o benchmarks [--frames 30] [--old-shaders DIR]

The Stanford bunny (meshes/stanford-bunny.obj) at 1920×1080 under the default camera and lights (an ambient
light and a point light by the eye), the default material with ``illumination`` set; pbr at its defaults
(base colour 0.8, metallic 0, roughness 0.5). A frame is ``Renderer.draw`` into an RGBA32F + 24-bit depth
framebuffer (the float path's targets) followed by ``glFinish``: the GL's whole work for the frame and nothing
else, no read-back (which every model pays alike and which would only dilute the ratios). The same frames
with the float read-back (``Renderer.render``, as benchmarks/frame_time.py times them) are timed beside them
for Phong shading. Every variant is interleaved round-robin (shadeview/bench/timing.py), so the shared
machine's noise falls on all alike; medians, and ratios of medians against phong in the same shading.

Diagnostics of where pbr's time goes: the Phong-shaded frame under the point light alone and under the
ambient light alone, in phong and pbr. ``--old-shaders DIR`` (a copy of shaders/ from another commit:
``git archive COMMIT shaders | tar -x -C DIR``) adds pbr drawn by that GLSL, for a before/after in one run.

Writes illumination_cost.json, illumination_cost.md and illumination_cost.png (if matplotlib is there).
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import json
import os
import platform
import subprocess
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from shadeview import AmbientLight, PointLight, Renderer, Scene

from shadeview.bench.timing import interleaved_samples, summary
from shadeview.io.writers import atomic_write

BUNNY = Path(__file__).resolve().parent.parent / "meshes" / "stanford-bunny.obj"
ILLUMINATIONS = ("phong", "blinn", "pbr")
SHADINGS = ("flat", "gouraud", "phong")
W, H = 1920, 1080
GOAL = 1.25  # issue 30: a pbr Phong frame of the bunny at 1080p ≤ 1.25× a phong one
# What the "before" row's GLSL (2f00144) did that this one does not (shaders/brdf_pars.glsl), stated with the table.
CHANGES = [
    "What made pbr cheaper (shaders/brdf_pars.glsl, gpu/uniforms.py), found with the diagnostic rows: under the "
    "ambient light alone the old pbr cost 1.8× phong, under the point light alone 1.1× "
    "(a 3-frame first run of the diagnostic rows with the old GLSL), so the albedo table's read "
    "was most of the gap. (1) The ambient albedo reads the material's row of the table, interpolated along "
    "roughness once on the host (`uniforms.brdf_row`, float64, then float32) and handed in as a vec3[32] uniform: "
    "two reads and one mix a fragment, against four `texelFetch`es (each a gather through llvmpipe's texture path) "
    "and three mixes. A roughness that varies per pixel (`PBR_ROUGHNESS_PER_PIXEL`) keeps the four-texel read. "
    "(2) Schlick's (1 − |V·H|)⁵ as three products, not `pow` (exp2 of log2 on llvmpipe). (3) π·D·Vis·N·L as "
    "α²·N·L / (t²·g_L·g_V): the π folded, one division, not two. N·V's visibility factor is shared between "
    "lights by Mesa's unrolling and common-subexpression pass, so it stays written once per light in the source. "
    "Uniforms for α², f0 or c_diff were not added: they are a few multiplies a fragment, and they would be wrong "
    "as soon as metallic and roughness come per texel.",
    "Same result within float rounding: tests/test_illumination.py passes with its bounds; against the old GLSL, "
    "on the bunny under four light sets × roughness 0, 0.13, 0.5, 1 × metallic 0, 0.6, 1, flat and Phong differ by "
    "under 1e-5 of max(|I|, 1); Gouraud by up to 6e-5 at roughness ≥ 0.5 and 6e-4 near a mirror (roughness ≤ "
    "0.13), where a vertex's peak D reaches 1e3–1e5 and t = (N·H)²(α² − 1) + 1 cancels, so rounding is amplified.",
]


def _with(scene: Scene, illumination: str, lights=None) -> Scene:
    changes = {"material": dataclasses.replace(scene.material, illumination=illumination)}
    if lights is not None:
        changes["lights"] = lights
    return scene.replace(**changes)


def _drawer(rnd: Renderer, scene: Scene, shading: str):
    ctx = rnd.ctx
    with rnd.current():
        fbo = ctx.framebuffer(ctx.renderbuffer((W, H), 4, dtype="f4"), ctx.depth_renderbuffer((W, H)))

    def frame() -> None:
        rnd.draw(scene, shading, fbo, (0, 0, W, H))
        with rnd.current():
            ctx.finish()

    return frame


def _git(*a: str) -> str:
    repo = Path(__file__).resolve().parent.parent
    return subprocess.run(["git", "-C", str(repo), *a], capture_output=True, text=True).stdout.strip()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", default="benchmarks")
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--backend", default="egl")
    ap.add_argument("--old-shaders", help="a shaders/ folder of another commit: its pbr beside this one's")
    ap.add_argument("--old-label", default="before", help="what --old-shaders is called in the report")
    ap.add_argument("--markdown-only", action="store_true", help="rewrite the .md and .png from the .json")
    args = ap.parse_args(argv)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    if args.markdown_only:
        report = json.loads((out / "illumination_cost.json").read_text())
        md = _markdown(report, report["meta"]["old_shaders"])
        atomic_write(str(out / "illumination_cost.md"), lambda fh: fh.write(md.encode()))
        _chart(report, out / "illumination_cost.png")
        return 0
    base = Scene.from_mesh(str(BUNNY)).with_overrides(width=W, height=H)
    ambient = tuple(light for light in base.lights if isinstance(light, AmbientLight))
    point = tuple(light for light in base.lights if isinstance(light, PointLight))
    variants, renderers = {}, []
    rnd = Renderer(W, H, backend=args.backend)
    renderers.append(rnd)
    try:
        for ill in ILLUMINATIONS:
            for sh in SHADINGS:
                variants[f"{ill}/{sh}"] = _drawer(rnd, _with(base, ill), sh)
        for ill in ("phong", "pbr"):  # with the float read-back, as frame_time.py's frames
            scene = _with(base, ill)
            variants[f"{ill}/phong+read"] = lambda s=scene: rnd.render(s, "phong")
            variants[f"{ill}/phong point only"] = _drawer(rnd, _with(base, ill, point), "phong")
            variants[f"{ill}/phong ambient only"] = _drawer(rnd, _with(base, ill, ambient), "phong")
        if args.old_shaders:
            old = Renderer(W, H, backend=args.backend, shader_root=args.old_shaders)
            old.programs.strict = False  # the old GLSL may lack uniforms this checkout's host code sets
            renderers.append(old)
            for sh in SHADINGS:
                variants[f"pbr {args.old_label}/{sh}"] = _drawer(old, _with(base, "pbr"), sh)
            variants[f"phong {args.old_label}/phong"] = _drawer(old, _with(base, "phong"), "phong")
        info = rnd.info
        samples = interleaved_samples(variants, args.frames, args.warmup)
        timed = {k: summary(v) for k, v in samples.items()}
    finally:
        for r in renderers:
            r.close()
    med = {k: v["median_ms"] for k, v in timed.items()}
    ratios, paired = {}, {}
    for ill in ILLUMINATIONS:
        for sh in SHADINGS:
            ratios[f"{ill}/{sh}"] = med[f"{ill}/{sh}"] / med[f"phong/{sh}"]
    ratios["pbr/phong+read"] = med["pbr/phong+read"] / med["phong/phong+read"]
    for what in ("point only", "ambient only"):
        ratios[f"pbr/phong {what}"] = med[f"pbr/phong {what}"] / med[f"phong/phong {what}"]
    if args.old_shaders:
        for sh in SHADINGS:
            ratios[f"pbr {args.old_label}/{sh}"] = med[f"pbr {args.old_label}/{sh}"] / med[f"phong/{sh}"]
        ratios[f"phong {args.old_label}/phong"] = med[f"phong {args.old_label}/phong"] / med["phong/phong"]
    meta = {"date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "commit": _git("rev-parse", "--short", "HEAD"),
            "dirty": bool(_git("status", "--porcelain", "--", "shadeview", "shaders", "benchmarks/illumination_cost.py")),
            "machine": f"{os.cpu_count()} cores, {platform.platform()}", "load_average": [round(x, 2) for x in os.getloadavg()],
            "python": platform.python_version(), "gl": info, "frames": args.frames, "warmup": args.warmup,
            "size": [W, H], "old_shaders": args.old_label if args.old_shaders else None}
    for key in ratios:  # the median of the per-round ratios against the same round's phong frame
        a, b = key.split("/", 1)
        against = "phong/phong" if a.startswith("phong ") else f"phong/{b}"
        paired[key] = float(np.median(np.asarray(samples[key]) / np.asarray(samples[against])))
    report = {"meta": meta, "timed": timed, "ratios": ratios, "paired": paired, "samples_ms": samples}
    atomic_write(str(out / "illumination_cost.json"), lambda fh: fh.write(json.dumps(report, indent=1).encode()))
    md = _markdown(report, args.old_label if args.old_shaders else None)
    atomic_write(str(out / "illumination_cost.md"), lambda fh: fh.write(md.encode()))
    _chart(report, out / "illumination_cost.png")
    print(md)
    return 0


def _markdown(report: dict, old: str | None) -> str:
    m, t, r, pr = report["meta"], report["timed"], report["ratios"], report["paired"]
    gl = m["gl"]
    cell = lambda k: f"{t[k]['median_ms']:.1f} ({t[k]['p25_ms']:.1f}–{t[k]['p75_ms']:.1f})"
    lines = ["# What each illumination model costs", "",
             f"Written by `python benchmarks/illumination_cost.py -o benchmarks` on {m['date']}, commit {m['commit']}"
             f"{' with uncommitted changes' if m['dirty'] else ''}. The Stanford bunny at {m['size'][0]}×{m['size'][1]}, "
             "default camera, lights (ambient + a point light by the eye) and material, pbr at its defaults (base 0.8, "
             "metallic 0, roughness 0.5). A frame is `Renderer.draw` into RGBA32F + depth then `glFinish` (no "
             f"read-back); {m['frames']} frames of every variant after {m['warmup']} warm-up rounds, all interleaved "
             "round-robin; median ms (p25–p75), the ratio of medians against phong in the same shading and, in brackets, "
             "the median of the per-round ratios (each frame against the same round's phong frame, drawn within a "
             "second of it: the steadier figure on a loaded machine).", "",
             f"**Machine:** {m['machine']}, shared with other work (load average at the end {m['load_average']}); "
             f"**GL:** {gl.get('renderer', '?')}, OpenGL {gl.get('version', '?')}. No GPU.", "",
             "| illumination | flat | × phong | Gouraud | × phong | Phong | × phong |", "|---|---:|---:|---:|---:|---:|---:|"]
    rows = [(ill, ill) for ill in ILLUMINATIONS] + ([(f"pbr {old}", f"pbr ({old}: the old GLSL)")] if old else [])
    for key, label in rows:
        cells = []
        for sh in SHADINGS:
            cells += [cell(f"{key}/{sh}"), f"{r[f'{key}/{sh}']:.2f}× ({pr[f'{key}/{sh}']:.2f})"]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    goal = max(r["pbr/phong"], pr["pbr/phong"])
    lines += ["", f"**Goal (issue 30): pbr Phong ≤ {GOAL}× phong Phong: {r['pbr/phong']:.2f}× "
              f"({pr['pbr/phong']:.2f} per round), {'met' if goal <= GOAL else 'missed'}.** "
              "With the float read-back in the frame (as "
              f"frame_time.py times it): {t['phong/phong+read']['median_ms']:.1f} against "
              f"{t['pbr/phong+read']['median_ms']:.1f} ms, {r['pbr/phong+read']:.2f}× ({pr['pbr/phong+read']:.2f}).", "",
              "Where pbr's time goes (Phong shading, one light type at a time):", "",
              "| lights | phong ms | pbr ms | × |", "|---|---:|---:|---:|"]
    for what in ("point only", "ambient only"):
        lines.append(f"| {what} | {cell(f'phong/phong {what}')} | {cell(f'pbr/phong {what}')} | "
                     f"{r[f'pbr/phong {what}']:.2f}× ({pr[f'pbr/phong {what}']:.2f}) |")
    if old:
        same = f"{r[f'phong {old}/phong']:.2f}× ({pr[f'phong {old}/phong']:.2f})"
        lines += ["", f"The old GLSL's phong Phong frame against this one's: {same} "
                  "(the programs are the same text: this is the run's noise floor)."]
    if old:
        lines += [""] + [x for c in CHANGES for x in (c, "")][:-1]
    return "\n".join(lines) + "\n"


def _chart(report: dict, path: Path) -> None:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    t = report["timed"]
    keys = list(ILLUMINATIONS) + ([f"pbr {report['meta']['old_shaders']}"] if report["meta"]["old_shaders"] else [])
    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=110)
    x = np.arange(len(SHADINGS))
    width = 0.8 / len(keys)
    for i, key in enumerate(keys):
        med = [t[f"{key}/{sh}"]["median_ms"] for sh in SHADINGS]
        err = [[m - t[f"{key}/{sh}"]["p25_ms"] for sh, m in zip(SHADINGS, med)],
               [t[f"{key}/{sh}"]["p75_ms"] - m for sh, m in zip(SHADINGS, med)]]
        ax.bar(x + (i - (len(keys) - 1) / 2) * width, med, width, yerr=err, label=key, capsize=2)
    ax.set_xticks(x, ["flat", "Gouraud", "Phong"])
    ax.set_ylabel("ms per 1920×1080 frame (median, p25–p75)")
    ax.set_title("Bunny, default lights, llvmpipe: draw + glFinish")
    ax.legend(fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    atomic_write(str(path), lambda fh: fh.write(buf.getvalue()))


if __name__ == "__main__":
    raise SystemExit(main())
