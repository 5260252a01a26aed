"""How long a batch of a million jobs takes to plan, and what it holds while it does.

    python benchmarks/batch_planning.py [--jobs-orbit 100000] [--light-sets 10]

Measures, for a manifest of 1 shading × an orbit of 100,000 × 10 light sets (10⁶ jobs, the default limit):

- the whole command: from ``shadeview batch`` starting to its first line (``batch: 1,000,000 jobs, ...``),
  which comes once the count is checked, the output folder claimed and the done jobs found, before any
  job runs; the process is then killed;
- in this process: counting, the lazy job sequence, and every job's key as the run hands it out, walked
  over all 10⁶ jobs, with the peak resident memory;
- one job's scene (what a worker builds before it renders), over 10,000 jobs of the long orbit;
- resuming: a batch of 2,000 tiny jobs (8×8) rendered, then its done check (each record read and its key
  and files checked), in this process and as the rerun's first line.

Prints one Markdown table (``> benchmarks/batch_planning.md``). Nothing is written outside a temporary folder.
"""

from __future__ import annotations

import argparse
import os
import resource
import select
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MESH = ROOT / "meshes" / "torus-48x24.obj"
LIGHT = '[ { type = "ambient", intensity = 0.1 }, { type = "directional", direction = [1, -1, -1], intensity = 1 } ]'


def write_case(folder: Path, orbit: int, light_sets: int) -> Path:
    (folder / "scene.toml").write_text(f'[mesh]\npath = "{MESH}"\n[render]\nwidth = 64\nheight = 48\n')
    lights = ",\n".join([LIGHT] * light_sets)
    manifest = folder / "batch.toml"
    manifest.write_text(f'scene = "scene.toml"\nout = "out"\n[sweep]\norbit = {{ count = {orbit} }}\n'
                        f'lights = [\n{lights}\n]\n')
    return manifest


def first_line_s(manifest: Path) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "shadeview", "batch", str(manifest), "--workers", "1"],
                            cwd=manifest.parent, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                            start_new_session=True)
    seen = b""
    try:
        while b"\n" not in seen and proc.poll() is None:
            if select.select([proc.stderr], [], [], 0.05)[0]:
                seen += os.read(proc.stderr.fileno(), 4096)
        return time.perf_counter() - t0, seen.decode().splitlines()[0]
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def in_process(manifest: Path) -> dict:
    from shadeview.batch.jobs import Keys, expand, job_count, job_scene
    from shadeview.batch.manifest import load_manifest
    from shadeview.batch.run import done_jobs

    m = load_manifest(str(manifest))
    base = m.base_scene()
    t0 = time.perf_counter()
    n = job_count(m)
    jobs = expand(m, base)
    key = Keys(m, base)
    done = done_jobs(m, jobs, key)
    t1 = time.perf_counter()
    for job in jobs:
        key(job)
    t2 = time.perf_counter()
    sample = [jobs[i] for i in range(0, n, n // 10_000)][:10_000]
    t3 = time.perf_counter()
    for job in sample:
        job_scene(m, base, job)
    t4 = time.perf_counter()
    assert len(done) == n
    return {"jobs": n, "plan_s": t1 - t0, "keys_s": t2 - t1, "scene_ms": (t4 - t3) / len(sample) * 1e3,
            "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def resume_case(folder: Path, jobs: int) -> dict:
    from shadeview.batch.jobs import Keys, expand
    from shadeview.batch.manifest import load_manifest
    from shadeview.batch.run import done_jobs

    (folder / "scene.toml").write_text(f'[mesh]\npath = "{MESH}"\n[render]\nwidth = 8\nheight = 8\n')
    manifest = folder / "batch.toml"
    manifest.write_text(f'scene = "scene.toml"\nout = "out"\n[sweep]\norbit = {{ count = {jobs} }}\n')
    subprocess.run([sys.executable, "-m", "shadeview", "batch", str(manifest)], cwd=folder, check=True,
                   capture_output=True)
    wall, line = first_line_s(manifest)
    m = load_manifest(str(manifest))
    base = m.base_scene()
    t0 = time.perf_counter()
    done = done_jobs(m, expand(m, base), Keys(m, base))
    per_record = (time.perf_counter() - t0) / jobs
    assert sum(done) == jobs
    return {"jobs": jobs, "wall_s": wall, "line": line, "per_record_us": per_record * 1e6}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orbit", type=int, default=100_000)
    ap.add_argument("--light-sets", type=int, default=10)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="shadeview-planning-") as tmp:
        manifest = write_case(Path(tmp), args.orbit, args.light_sets)
        wall, line = first_line_s(manifest)
        r = in_process(manifest)
    with tempfile.TemporaryDirectory(prefix="shadeview-resume-") as tmp:
        resumed = resume_case(Path(tmp), 2000)
    print("# Planning a batch of a million jobs (`python benchmarks/batch_planning.py > benchmarks/batch_planning.md`)\n")
    print(f"1 shading × an orbit of {args.orbit:,} × {args.light_sets} light sets, a fresh output folder; the "
          f"command's first line: `{line}`\n")
    print("| jobs | command to its first line (s) | count, jobs, keys, done check (s) | every job's key (s) | "
          "a job's scene (ms) | peak RSS of this process (MB) |")
    print("|---|---|---|---|---|---|")
    print(f"| {r['jobs']:,} | {wall:.2f} | {r['plan_s']:.3f} | {r['keys_s']:.2f} | {r['scene_ms']:.3f} | "
          f"{r['rss_mb']:.0f} |")
    print(f"\nResuming {resumed['jobs']:,} done jobs: the done check reads each record and checks its key and "
          f"files, {resumed['per_record_us']:.0f} µs a record (warm page cache), so about "
          f"{resumed['per_record_us']:.0f} s for 10⁶; the rerun's first line, `{resumed['line']}`, came "
          f"{resumed['wall_s']:.2f} s after it started.")
    print("\nThe keys are made as the jobs are handed out, not before the first one. Before this planner (commit "
          "aba7e5c), each job's key recomputed the whole orbit: 15.7 ms a job for an orbit of 100,000 on this "
          "machine, so 10⁶ jobs were 4.4 hours of silence before the first line, and all of them were built "
          "in one list (3·10⁸ ended in a MemoryError).")


if __name__ == "__main__":
    main()
