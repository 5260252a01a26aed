"""A Draco-compressed glTF against the same mesh uncompressed: the load of a million faces, side by side.

    python benchmarks/draco_load.py -o benchmarks        # writes draco_load.json and draco_load.md

The goal (issue 30): a KHR_draco_mesh_compression file of a million faces loads in at most twice the time of
the same file uncompressed. The mesh is made in a temporary folder, never in the repository: a 709 × 709
grid of vertices (1,002,528 faces) bent into a wavy sheet, with its analytic normals and its texture
coordinates, written as a .glb twice: float32 attributes and uint32 indices; and compressed by DracoPy at
compression level 6 with positions at 14 bits, normals at 10 and texture coordinates at 12 (the defaults
of Blender's glTF exporter), the vertex order Draco's own, as an exporter writes it. Each figure is one
fresh process timing ``load_parts`` (read, decode, normals checked, the Mesh built) after its imports, and
within it the time in ``DracoPy.decode``; the runs of the two files interleaved, median of --repeats.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SIDE = 709  # vertices a side: 2 · 708² = 1,002,528 faces
BITS = {"position": 14, "normal": 10, "tex_coord": 12}
LEVEL = 6
GOAL = 2.0
TIMED = """
import json, sys, time
from shadeview.io.loaders import load_parts
import DracoPy  # imported before the clock, as shadeview's own modules are
decode, spent = DracoPy.decode, []
def timed_decode(data):
    t = time.perf_counter()
    try:
        return decode(data)
    finally:
        spent.append(time.perf_counter() - t)
DracoPy.decode = timed_decode
t = time.perf_counter()
parts = load_parts(sys.argv[1])
s = time.perf_counter() - t
print(json.dumps({"s": s, "decode_s": sum(spent), "faces": sum(p.mesh.n_faces for p in parts)}))
"""


def sheet():
    """(positions, faces, normals, uvs) of the wavy sheet z = 0.05·sin(6πx)·cos(4πy) over the unit square."""
    u = np.linspace(0.0, 1.0, SIDE)
    x, y = np.meshgrid(u, u, indexing="xy")
    z = 0.05 * np.sin(6 * np.pi * x) * np.cos(4 * np.pi * y)
    dzdx = 0.05 * 6 * np.pi * np.cos(6 * np.pi * x) * np.cos(4 * np.pi * y)
    dzdy = -0.05 * 4 * np.pi * np.sin(6 * np.pi * x) * np.sin(4 * np.pi * y)
    positions = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    normals = np.column_stack([-dzdx.ravel(), -dzdy.ravel(), np.ones(SIDE * SIDE)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    i = np.arange(SIDE - 1)
    a = (i[None, :] + SIDE * i[:, None]).ravel()
    faces = np.concatenate([np.column_stack([a, a + 1, a + SIDE + 1]), np.column_stack([a, a + SIDE + 1, a + SIDE])])
    return positions, faces, normals, np.column_stack([x.ravel(), 1.0 - y.ravel()])


def write_files(folder: Path) -> dict[str, Path]:
    sys.path.insert(0, str(ROOT / "tests"))
    import DracoPy
    from gltf_files import Gltf

    p, f, n, uv = sheet()
    g = Gltf()
    g.node(mesh=g.mesh(g.primitive(p, f, NORMAL=n, TEXCOORD_0=uv)))
    plain = g.write_glb(folder / "plain.glb")
    data = DracoPy.encode(p, f, quantization_bits=BITS["position"], compression_level=LEVEL, normals=n,
                          normal_quantization_bits=BITS["normal"], tex_coord=uv,
                          tex_coord_quantization_bits=BITS["tex_coord"])
    m = DracoPy.decode(data)
    ids = {a["attribute_type"]: a["unique_id"] for a in m.attributes}
    g = Gltf()
    count = len(m.points)
    acc = lambda t: g._add("accessors", {"componentType": 5126, "count": count, "type": t})  # noqa: E731
    prim = {"attributes": {"POSITION": acc("VEC3"), "NORMAL": acc("VEC3"), "TEXCOORD_0": acc("VEC2")},
            "indices": g._add("accessors", {"componentType": 5125, "count": m.faces.size, "type": "SCALAR"}),
            "extensions": {"KHR_draco_mesh_compression": {"bufferView": g.view(data), "attributes": {
                "POSITION": ids[0], "NORMAL": ids[1], "TEXCOORD_0": ids[3]}}}}
    g.node(mesh=g.mesh(prim))
    g.doc["extensionsUsed"] = g.doc["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    return {"uncompressed": plain, "draco": g.write_glb(folder / "draco.glb")}


def timed(path: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    done = subprocess.run([sys.executable, "-c", TIMED, str(path)], capture_output=True, text=True, env=env,
                          check=True, timeout=600)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", type=Path, default=Path("benchmarks"))
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="shadeview-draco-") as tmp:
        files = write_files(Path(tmp))
        sizes = {k: p.stat().st_size for k, p in files.items()}
        runs = {k: [] for k in files}
        for _ in range(args.repeats):
            for name, path in files.items():  # interleaved: a busy spell of the machine falls on both
                runs[name].append(timed(path))
    median = {k: statistics.median(r["s"] for r in v) for k, v in runs.items()}
    faces = {k: v[0]["faces"] for k, v in runs.items()}
    ratio = median["draco"] / median["uncompressed"]
    decode = statistics.median(r["decode_s"] for r in runs["draco"])
    load = (load_before, os.getloadavg()[0])  # the machine's one-minute load: how much it shared the cores
    report: dict = {"date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"), "cores": os.cpu_count(),
              "platform": platform.platform(), "python": platform.python_version(), "repeats": args.repeats,
              "quantization_bits": BITS, "compression_level": LEVEL, "file_bytes": sizes, "faces": faces,
              "load_average": load, "median_s": median, "draco_decode_median_s": decode, "ratio": ratio, "goal": GOAL,
              "met": ratio <= GOAL, "runs": runs}
    args.out.mkdir(parents=True, exist_ok=True)
    tmp_json = args.out / "draco_load.json.tmp"
    tmp_json.write_text(json.dumps(report, indent=1) + "\n")
    os.replace(tmp_json, args.out / "draco_load.json")
    lines = [
        "# Draco against uncompressed: loading a million faces", "",
        f"Written by `python benchmarks/draco_load.py -o benchmarks` on {report['date']}, {report['cores']} cores, "
        f"{report['platform']}, load average {load[0]:.1f} before and {load[1]:.1f} after (other work on the "
        f"same cores); median of {args.repeats} interleaved runs, each a fresh process timing `load_parts` "
        "after its imports. The mesh: a wavy 709 × 709 sheet with normals and texture coordinates "
        f"(see the script's docstring); Draco at compression level {LEVEL}, positions {BITS['position']} bits, "
        f"normals {BITS['normal']}, texture coordinates {BITS['tex_coord']}.", "",
        "| file | faces | file MB | median s | runs s |", "|---|---:|---:|---:|---|"]
    for k in files:
        lines.append(f"| {k} | {faces[k]:,} | {sizes[k] / 1e6:.1f} | {median[k]:.3f} | "
                     f"{', '.join(format(r['s'], '.3f') for r in runs[k])} |")
    lines += ["", f"Draco / uncompressed: {ratio:.2f}× (goal ≤ {GOAL:.0f}×): {'met' if ratio <= GOAL else 'missed'}.",
              "", f"Of the Draco load, {decode:.3f} s (median) is `DracoPy.decode` itself, one thread of C++; the rest is "
              "the same path as the uncompressed file's. The ratio depends on the compression level (decoding "
              "slows as the level rises: about 0.3 s at level 0 and 1.4 s at level 7 for this mesh, measured once "
              "apart from this table) and on how fast the rest of the load is: a faster uncompressed path "
              "raises it."]
    tmp_md = args.out / "draco_load.md.tmp"
    tmp_md.write_text("\n".join(lines) + "\n")
    os.replace(tmp_md, args.out / "draco_load.md")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
