"""Batch throughput: images per second against worker count, local pool and Dask.

    python benchmarks/throughput.py -o benchmarks          # writes throughput.json and throughput.md

For the Stanford bunny and the 20,480-face icosphere at 512x512, a manifest
of orbit views (Phong, colour only) is rendered with ``shadeview batch
--force`` by the local process pool and by Dask on a LocalCluster, with one
worker and then one per core. Each figure is the wall time of the whole
command (process start-up, contexts, compilation and all jobs), for two job
counts; the difference of the two gives the cost per job and the rest is the
fixed start-up cost. All runs of a mesh are interleaved, median of --repeats.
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
import time
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUNNY = ROOT.parent / "shared" / "meshes" / "stanford-bunny.obj"


def write_case(folder: Path, mesh: str, jobs: int) -> Path:
    scene = folder / "scene.toml"
    mesh_table = f'path = "{mesh}"' if mesh.endswith(".obj") else 'primitive = "icosphere"\nsubdivisions = 5'
    scene.write_text(f"[mesh]\n{mesh_table}\n[render]\nwidth = 512\nheight = 512\nshading = \"phong\"\n")
    manifest = folder / f"batch-{jobs}.toml"
    manifest.write_text(f'scene = "scene.toml"\nout = "out-{jobs}"\n[sweep]\norbit = {{ count = {jobs} }}\n')
    return manifest


def timed_run(manifest: Path, executor: str, workers: int) -> float:
    cmd = [sys.executable, "-m", "shadeview", "batch", str(manifest), "--force", "--workers", str(workers),
           "--executor", executor]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=1200)
    if r.returncode != 0:
        raise SystemExit(f"throughput: {' '.join(cmd)} failed: {r.stderr[-500:]}")
    return time.perf_counter() - t0


def measure(mesh: str, counts, worker_counts, executors, repeats: int, log) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory(prefix="shadeview-throughput-") as tmp:
        manifests = {n: write_case(Path(tmp), mesh, n) for n in counts}
        plan = [(e, w, n) for e in executors for w in worker_counts for n in counts]
        times = {key: [] for key in plan}
        for rep in range(repeats):
            for key in plan[rep % len(plan):] + plan[: rep % len(plan)]:  # interleaved, rotating start
                times[key].append(timed_run(manifests[key[2]], key[0], key[1]))
                print(f"throughput: {Path(mesh).name} {key[0]} workers={key[1]} jobs={key[2]}: "
                      f"{times[key][-1]:.2f} s", file=log, flush=True)
        for e in executors:
            for w in worker_counts:
                small, large = (statistics.median(times[(e, w, n)]) for n in counts)
                per_job = (large - small) / (counts[1] - counts[0])
                rows.append({"mesh": Path(mesh).name, "executor": e, "workers": w, "jobs": counts[1],
                             "wall_s": large, "images_per_s": counts[1] / large,
                             "steady_images_per_s": 1.0 / per_job if per_job > 0 else float("inf"),
                             "per_job_ms": per_job * 1e3, "startup_s": small - per_job * counts[0]})
    return rows


def derived(rows: list[dict]) -> list[str]:
    lines = []
    by = {(r["mesh"], r["executor"], r["workers"]): r for r in rows}
    meshes = sorted({r["mesh"] for r in rows})
    workers = sorted({r["workers"] for r in rows})
    for m in meshes:
        for e in ("local", "dask"):
            one, many = by.get((m, e, workers[0])), by.get((m, e, workers[-1]))
            if one and many and workers[-1] > workers[0]:
                eff = many["steady_images_per_s"] / one["steady_images_per_s"] / (workers[-1] / workers[0])
                lines.append(f"- {m}, {e}: {workers[-1]} workers render {many['steady_images_per_s']:.1f} images/s "
                             f"once started, {eff:.0%} scaling efficiency against one worker.")
        local, dask = by.get((m, "local", workers[-1])), by.get((m, "dask", workers[-1]))
        if local and dask:
            lines.append(f"- {m}: Dask against the local pool at {workers[-1]} workers: "
                         f"{dask['per_job_ms'] / local['per_job_ms']:.2f}x the time per job, start-up "
                         f"{dask['startup_s']:.1f} s against {local['startup_s']:.1f} s.")
    return lines


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("-o", "--output", type=Path, required=True, help="folder for throughput.json and throughput.md")
    p.add_argument("--repeats", type=int, default=3, help="runs per figure (median)")
    p.add_argument("--jobs", type=int, nargs=2, default=(8, 48), metavar=("SMALL", "LARGE"),
                   help="the two job counts whose difference gives the cost per job")
    p.add_argument("--quick", action="store_true", help="one repeat, 4 and 12 jobs, the icosphere only")
    args = p.parse_args()
    cores = os.cpu_count() or 1
    workers = sorted({1, cores})
    counts = (4, 12) if args.quick else tuple(args.jobs)
    meshes = ["icosphere"] if args.quick or not BUNNY.exists() else [str(BUNNY), "icosphere"]
    rows = []
    for mesh in meshes:
        rows += measure(mesh, counts, workers, ("local", "dask"), 1 if args.quick else args.repeats, sys.stderr)
    payload = {"date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "cores": cores,
               "platform": platform.platform(), "rows": rows}
    args.output.mkdir(parents=True, exist_ok=True)
    (args.output / "throughput.json").write_text(json.dumps(payload, indent=1) + "\n")
    (args.output / "throughput.md").write_text(report(payload))
    print(f"throughput: wrote {args.output}/throughput.json and throughput.md", file=sys.stderr)


def report(p: dict) -> str:
    head = ["# Batch throughput", "", f"Written by `python benchmarks/throughput.py -o benchmarks` on {p['date']}, "
            f"{p['cores']} cores, {p['platform']}. 512x512 Phong, colour PNG only, EGL llvmpipe.", "",
            "| mesh | executor | workers | images/s (whole run of the larger batch) | images/s once started | "
            "ms per job | start-up s |", "|---|---|---:|---:|---:|---:|---:|"]
    body = [f"| {r['mesh']} | {r['executor']} | {r['workers']} | {r['images_per_s']:.2f} | "
            f"{r['steady_images_per_s']:.2f} | {r['per_job_ms']:.0f} | {r['startup_s']:.1f} |" for r in p["rows"]]
    local = [r for r in p["rows"] if r["executor"] == "local" and r["workers"] == 1]
    per_job = min(r["per_job_ms"] for r in local) if local else float("nan")
    capacity = 64 * 1000 / per_job
    tail = ["", "## What it means", "", *derived(p["rows"]), "",
            "- Two workers on two cores scale by well under 2x because llvmpipe already spreads one worker's "
            "rasterising over every core (LP_NUM_THREADS defaults to the core count); on a GPU, or with one core per "
            "worker, the pool scales with the workers.",
            f"- On 64 workers: a job costs one worker about {per_job:.0f} ms here (render, PNG encoding, the atomic "
            f"write and its record), so 64 workers could produce about {capacity:,.0f} images/s. The parent only "
            "collects a small result per job, but Dask documents roughly 1 ms of scheduler time per task (not measured here), a ceiling of about "
            "1,000 tasks/s: at this job size and scale the scheduler, not rendering, would set the pace, and larger "
            "jobs (more pixels, or several views per task) or one local pool per machine keep it out of the way. "
            "The fixed start-up (processes, contexts, compilation) is paid once per worker, not per job.", ""]
    return "\n".join(head + body + tail)


if __name__ == "__main__":
    main()
