"""What runs inside a worker process: one renderer for the process's life, one job at a time.

A job writes its files atomically, then its record (``.batch/NNNNN.json``),
also atomically: the record is the proof that the files are whole.
"""

from __future__ import annotations

import json
import os
import traceback

import numpy as np

from ..errors import ShadeviewError
from ..writers import atomic_write, write_image
from .jobs import Job, job_key, job_scene, metadata
from .manifest import load_manifest

STATE_DIR = ".batch"
_cache: dict = {}  # per process: the renderer, and each manifest with its loaded base scene


def record_path(out: str, index: int, failed: bool = False) -> str:
    return os.path.join(out, STATE_DIR, f"{index:05d}{'.failed' if failed else ''}.json")


def _renderer(backend: str):
    from ..renderer import Renderer

    r = _cache.get("renderer")
    if r is None:
        r = _cache["renderer"] = Renderer(backend=backend, quiet=True)
    return r


def _manifest(path: str):
    if path not in _cache:
        m = load_manifest(path)
        _cache[path] = (m, m.base_scene())
    return _cache[path]


def run_job(manifest_path: str, job: Job, backend: str = "auto") -> dict:
    """Render one job; never raises for the job's own failure, which is recorded instead."""
    manifest, base = _manifest(manifest_path)
    if os.environ.get("SHADEVIEW_TEST_CRASH_JOB") == str(job.index):
        os._exit(3)  # the tests' way to kill a worker mid-job, as a segfaulting driver would
    try:
        scene = job_scene(manifest, base, job)
        frame = _renderer(backend).render_frame(scene, job.shading, depth="depth" in manifest.outputs,
                                                normal="normal" in manifest.outputs)
        files = job.files(manifest)
        for kind, name in files.items():
            path = os.path.join(manifest.out, name)
            if kind == "color":
                write_image(path, frame.color)
            else:
                data = frame.depth if kind == "depth" else frame.normal
                atomic_write(path, lambda fh, d=data: np.save(fh, np.asarray(d, dtype=np.float32)))
        record = {**metadata(manifest, scene, job), "key": job_key(manifest, scene, job)}
        _write_record(record_path(manifest.out, job.index), record)
        failed = record_path(manifest.out, job.index, failed=True)
        if os.path.exists(failed):
            os.unlink(failed)
        return {"index": job.index, "ok": True}
    except Exception as exc:  # a job's failure is data for the summary, not the end of the batch
        message = str(exc) if isinstance(exc, ShadeviewError) else f"{type(exc).__name__}: {exc}"
        _write_record(record_path(manifest.out, job.index, failed=True),
                      {"index": job.index, "error": message, "traceback": traceback.format_exc()})
        return {"index": job.index, "ok": False, "error": message}


def record_failure(out: str, index: int, message: str) -> None:
    _write_record(record_path(out, index, failed=True), {"index": index, "error": message})


def _write_record(path: str, record: dict) -> None:
    atomic_write(path, lambda fh: fh.write((json.dumps(record, sort_keys=True) + "\n").encode()))
