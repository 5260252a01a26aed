"""Cast shadows' cost: the bunny at 1920×1080 under one shadowed directional light, against the same frame
without shadows, and a frame after a camera-only change (the shadow map kept), interleaved, medians.

    python benchmarks/shadows.py [-o benchmarks] [--frames 15]

writes shadows.md (llvmpipe on this machine; goals: ≤ 1.3× with shadows, ≤ 1.1× after a camera move).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import statistics
import time
from pathlib import Path

import numpy as np

from shadeview import AmbientLight, Camera, DirectionalLight, Scene, load_mesh, shadows
from shadeview.renderer import Renderer

BUNNY = Path(__file__).resolve().parent.parent.parent / "shared" / "meshes" / "stanford-bunny.obj"


SMALL_TILE = 256
SMALL_REDRAWN = f"shadows, map redrawn, {SMALL_TILE}² tile"
SMALL_KEPT = f"shadows, camera moved (map kept), {SMALL_TILE}² tile"


@contextlib.contextmanager
def _tile_cap(size: int):
    cap = shadows.MAX_TILE
    shadows.MAX_TILE = size
    try:
        yield
    finally:
        shadows.MAX_TILE = cap


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("-o", "--output", default=str(Path(__file__).resolve().parent))
    ap.add_argument("--frames", type=int, default=15)
    args = ap.parse_args()
    mesh = load_mesh(str(BUNNY))
    c, r = mesh.center, mesh.radius
    base = Scene(mesh=mesh, lights=(AmbientLight(0.2), DirectionalLight((0.4, -1.0, -0.5), 0.8, shadows=True)),
                 camera=Camera(eye=tuple(c + r * np.array([0.6, 0.5, 2.6])), target=tuple(c)))
    plain = base.replace(lights=(base.lights[0], dataclasses.replace(base.lights[1], shadows=False)))
    eyes = [tuple(c + r * np.array([2.6 * np.sin(a), 0.5, 2.6 * np.cos(a)])) for a in np.linspace(0, 1.0, 8)]
    times = {"no shadows": [], "shadows, map redrawn": [], "no shadows, camera moved": [],
             "shadows, camera moved (map kept)": [], SMALL_REDRAWN: [], SMALL_KEPT: []}
    passes = {}
    small = Renderer(1920, 1080)
    with Renderer(1920, 1080) as rnd, small:
        for scene in (plain, base):  # compile and upload outside the timing
            rnd.render_image(scene)
            with _tile_cap(SMALL_TILE):
                small.render_image(scene)
        for k in range(args.frames):
            t = time.perf_counter()
            rnd.render_image(plain)
            times["no shadows"].append(time.perf_counter() - t)
            light = dataclasses.replace(base.lights[1], direction=(0.4 + 1e-6 * (k + 1), -1.0, -0.5))
            redraw = base.replace(lights=(base.lights[0], light))  # a new light: the map is drawn again
            before = rnd.shadow_passes
            t = time.perf_counter()
            rnd.render_image(redraw)
            times["shadows, map redrawn"].append(time.perf_counter() - t)
            passes["redrawn"] = rnd.shadow_passes - before
            moved = redraw.replace(camera=dataclasses.replace(redraw.camera, eye=eyes[k % len(eyes)]))
            t = time.perf_counter()
            rnd.render_image(plain.replace(camera=moved.camera))
            times["no shadows, camera moved"].append(time.perf_counter() - t)
            before = rnd.shadow_passes
            t = time.perf_counter()
            rnd.render_image(moved)
            times["shadows, camera moved (map kept)"].append(time.perf_counter() - t)
            passes["moved"] = rnd.shadow_passes - before
            with _tile_cap(SMALL_TILE):  # the same two frames with a map a quarter of the frame's height
                t = time.perf_counter()
                small.render_image(redraw)
                times[SMALL_REDRAWN].append(time.perf_counter() - t)
                t = time.perf_counter()
                small.render_image(moved)
                times[SMALL_KEPT].append(time.perf_counter() - t)
        info = rnd.info
        tile = rnd._shadow.size
    # each frame against the frame without shadows from the same eye
    against = {"no shadows": "no shadows", "shadows, map redrawn": "no shadows",
               "no shadows, camera moved": "no shadows, camera moved",
               "shadows, camera moved (map kept)": "no shadows, camera moved",
               SMALL_REDRAWN: "no shadows", SMALL_KEPT: "no shadows, camera moved"}
    lines = ["# Cast shadows: what they cost", "",
             f"The Stanford bunny ({mesh.n_faces:,} faces), 1920×1080, Phong, 8-bit output (`render_image`), one "
             f"directional light; {args.frames} frames of each, interleaved; medians. {info.get('renderer', '')}, "
             f"backend {info.get('backend', '')}. Shadow atlas {tile[0]}×{tile[1]} (R32F). Made with "
             "`python benchmarks/shadows.py`. The last two rows cap the tile at "
             f"{SMALL_TILE}² (a texel per four pixels), to show what a map's size does not change: the pass's "
             "geometry (every facet set up once more) and the lookup's arithmetic.", "",
             "| frame | median ms | × no shadows, same eye | goal | shadow passes a frame |", "|---|---|---|---|---|"]
    goals = {"shadows, map redrawn": "≤ 1.3×", "shadows, camera moved (map kept)": "≤ 1.1×"}
    npass = {"shadows, map redrawn": passes["redrawn"], "shadows, camera moved (map kept)": passes["moved"],
             SMALL_REDRAWN: passes["redrawn"], SMALL_KEPT: passes["moved"]}
    for name, ts in times.items():
        ms = statistics.median(ts) * 1e3
        ratio = ms / (statistics.median(times[against[name]]) * 1e3)
        lines.append(f"| {name} | {ms:.1f} | {ratio:.2f}× | {goals.get(name, '')} | {npass.get(name, 0)} |")
    out = Path(args.output) / "shadows.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
