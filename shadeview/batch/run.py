"""The batch command: plan, skip what is done, run, show progress, write index.jsonl."""

from __future__ import annotations

import json
import os
import sys

from ..errors import ShadeviewError
from ..progress import Progress
from ..writers import atomic_write
from .jobs import expand, job_key, job_scene
from .manifest import load_manifest
from .worker import STATE_DIR, record_failure, record_path


def prepare_output(out: str) -> None:
    """The output folder must be writable before any job runs. Temporary files
    that a killed run left behind are removed, so a resumed run ends with
    exactly the files of a clean one."""
    if os.path.exists(out) and not os.path.isdir(out):
        raise ShadeviewError(f"{out}: exists and is not a folder")
    try:
        os.makedirs(os.path.join(out, STATE_DIR), exist_ok=True)
        probe = os.path.join(out, STATE_DIR, ".write-test")
        with open(probe, "wb") as fh:
            fh.write(b"ok")
        os.unlink(probe)
        for folder in (out, os.path.join(out, STATE_DIR)):
            for name in os.listdir(folder):
                if name.startswith(".shadeview-") and name.endswith(".part"):
                    os.unlink(os.path.join(folder, name))
    except OSError as exc:
        raise ShadeviewError(f"{out}: the output folder cannot be written ({exc.strerror})") from None


def job_keys(manifest, base, jobs) -> dict[int, str]:
    """Each job's key, computed once while the inputs are at hand: a Dask batch
    must still recognise its records after the input files are gone."""
    return {job.index: job_key(manifest, job_scene(manifest, base, job), job) for job in jobs}


def is_done(manifest, job, key: str) -> bool:
    """Its record exists, was made for the same parameters and scene, and its files are there."""
    path = record_path(manifest.out, job.index)
    try:
        with open(path, encoding="utf-8") as fh:
            recorded = json.load(fh).get("key")
    except (OSError, ValueError):
        return False
    if recorded != key:
        return False  # the manifest or the scene changed since: render it again
    return all(os.path.exists(os.path.join(manifest.out, f)) for f in job.files(manifest).values())


def main(manifest_path: str, *, workers: int | None = None, executor: str = "local", scheduler: str | None = None,
         force: bool = False, backend: str = "auto", log=sys.stderr, stats: dict | None = None) -> int:
    """Run a manifest's batch; ``stats`` (Dask only) receives the cost split, see ``executors.run_dask``."""
    manifest = load_manifest(manifest_path)
    base = manifest.base_scene()  # a bad scene fails here, before any job
    prepare_output(manifest.out)
    jobs = expand(manifest, base)
    keys = job_keys(manifest, base, jobs)
    todo = jobs if force else [j for j in jobs if not is_done(manifest, j, keys[j.index])]
    workers = max(1, min(workers or os.cpu_count() or 1, len(todo) or 1))
    print(f"batch: {len(jobs)} jobs, {len(jobs) - len(todo)} already done, {len(todo)} to render on {workers} "
          f"{executor} worker{'s' if workers > 1 else ''}", file=log, flush=True)
    progress = Progress("batch", len(todo), stream=log)
    failures = {}

    def on_done(result):
        if not result["ok"]:
            failures[result["index"]] = result["error"]
            if result.get("crashed"):  # the worker died before it could record the failure itself
                record_failure(manifest.out, result["index"], result["error"])
        progress.update(result["ok"])

    if todo:
        from . import executors

        if executor == "dask":
            executors.run_dask(manifest, base, todo, keys, scheduler, workers, backend, on_done, stats)
        else:
            executors.run_local(manifest.path, todo, keys, workers, backend, on_done)
        progress.close()
    write_index(manifest, jobs, keys)
    if failures:
        print(f"batch: {len(failures)} of {len(jobs)} jobs failed:", file=log)
        for index in sorted(failures)[:20]:
            print(f"  job {index:05d}: {failures[index]}", file=log)
        return 1
    print(f"batch: all {len(jobs)} jobs done; index in {os.path.join(manifest.out, 'index.jsonl')}", file=log)
    return 0


def write_index(manifest, jobs, keys) -> None:
    """index.jsonl in job order, from the records of the jobs that are done."""
    lines = []
    for job in jobs:
        if is_done(manifest, job, keys[job.index]):
            with open(record_path(manifest.out, job.index), encoding="utf-8") as fh:
                lines.append(json.dumps(json.load(fh), sort_keys=True))
    atomic_write(os.path.join(manifest.out, "index.jsonl"), lambda fh: fh.write(("\n".join(lines) + "\n").encode()))
