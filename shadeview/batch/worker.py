"""What runs inside a worker process: one renderer for the process's life, one job at a time.

A job's files are encoded to bytes once (``render_files``), then stored
(``store``): each file atomically, then its record (``.batch/NNNNN.json``),
also atomically, so the record is the proof that the files are whole. A local
worker does both; a Dask worker only renders and encodes, and the client,
which alone sees the output folder, stores. The same bytes either way.
"""

from __future__ import annotations

import io
import json
import os
import time
import traceback

import numpy as np

from ..errors import ShadeviewError
from ..writers import atomic_write, png_bytes, to_uint8
from .jobs import Job, job_scene, metadata
from .manifest import load_manifest

STATE_DIR = ".batch"
_cache: dict = {}  # per process: the renderer, and each manifest with its loaded base scene


def record_path(out: str, index: int, failed: bool = False) -> str:
    return os.path.join(out, STATE_DIR, f"{index:05d}{'.failed' if failed else ''}.json")


def raster_threads() -> int:
    """Threads of this process that llvmpipe started to rasterise (0 on any other driver)."""
    count = 0
    try:
        for tid in os.listdir("/proc/self/task"):
            with open(f"/proc/self/task/{tid}/comm", encoding="ascii", errors="replace") as fh:
                count += fh.read().startswith("llvmpipe")
    except OSError:  # not Linux, or a thread that ended while we looked
        pass
    return count


def set_raster_share(threads: int) -> None:
    """Give this process's llvmpipe ``threads`` raster threads, unless the user chose already.

    llvmpipe reads LP_NUM_THREADS when a context is made and otherwise starts
    one thread per core, so N workers on N cores would run N² threads that
    fight over the cores. A GPU driver ignores the variable.
    """
    if "renderer" not in _cache:
        os.environ.setdefault("LP_NUM_THREADS", str(max(1, int(threads))))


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


def _npy(data) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.asarray(data, dtype=np.float32))
    return buf.getvalue()


def _png(rgb) -> bytes:
    # Level 3 makes the same size as level 6 here (63 against 60 KB for a 512² bunny) in a third of the time
    # (4 against 11 ms), and encoding is the serial part of a job that the raster threads cannot share.
    return png_bytes(to_uint8(rgb), level=3)


def render_files(manifest, base, job: Job, backend: str, timing: dict | None = None) -> dict[str, bytes]:
    """The job's files, by name, encoded; ``timing`` receives render and encode seconds."""
    t0 = time.perf_counter()
    scene = job_scene(manifest, base, job)
    # A PNG's colour comes from the 8-bit target; an NPY's stays float.
    frame = _renderer(backend).render_frame(scene, job.shading, depth="depth" in manifest.outputs,
                                            normal="normal" in manifest.outputs, uint8=manifest.format == "png")
    t1 = time.perf_counter()
    files = {}
    for kind, name in job.files(manifest).items():
        if kind == "color":
            files[name] = _png(frame.color) if manifest.format == "png" else _npy(frame.color)
        else:
            files[name] = _npy(frame.depth if kind == "depth" else frame.normal)
    if timing is not None:
        timing["render_s"], timing["encode_s"] = t1 - t0, time.perf_counter() - t1
    return files


def store(manifest, base, job: Job, key: str, files: dict[str, bytes]) -> None:
    """Write the files atomically, then the record that proves them whole."""
    for name, data in files.items():
        atomic_write(os.path.join(manifest.out, name), lambda fh, d=data: fh.write(d))
    record = {**metadata(manifest, job_scene(manifest, base, job), job), "key": key}
    _write_record(record_path(manifest.out, job.index), record)
    failed = record_path(manifest.out, job.index, failed=True)
    if os.path.exists(failed):
        os.unlink(failed)


def failure(out: str, index: int, exc: BaseException) -> dict:
    """Record a job's failure (with its traceback) and return the result that reports it."""
    message = error_message(exc)
    _write_record(record_path(out, index, failed=True),
                  {"index": index, "error": message, "traceback": traceback.format_exc()})
    return {"index": index, "ok": False, "error": message}


def error_message(exc: BaseException) -> str:
    return str(exc) if isinstance(exc, ShadeviewError) else f"{type(exc).__name__}: {exc}"


def _crash_hook(job: Job) -> None:
    if os.environ.get("SHADEVIEW_TEST_CRASH_JOB") == str(job.index):
        os._exit(3)  # the tests' way to kill a worker mid-job, as a segfaulting driver would


def run_job(manifest_path: str, job: Job, key: str, backend: str = "auto") -> dict:
    """Local pool: render one job and store it; never raises for the job's own failure, which is recorded."""
    manifest, base = _manifest(manifest_path)
    _crash_hook(job)
    try:
        store(manifest, base, job, key, render_files(manifest, base, job, backend))
        return {"index": job.index, "ok": True, "raster_threads": raster_threads()}
    except Exception as exc:  # noqa: BLE001 - a job's failure is data for the summary, not the end of the batch
        return failure(manifest.out, job.index, exc)


def render_remote(payload, job: Job, backend: str = "auto") -> dict:
    """Dask worker: render and encode one job from the shipped manifest and scene; touch no file.

    The files travel back as bytes for the client to store; a failure travels
    back as its message and traceback for the client to record.
    """
    manifest, base = payload
    _crash_hook(job)
    timing: dict = {}
    try:
        files = render_files(manifest, base, job, backend, timing)
    except Exception as exc:  # noqa: BLE001 - travels back as data, like a local job's failure
        return {"index": job.index, "ok": False, "error": error_message(exc), "traceback": traceback.format_exc()}
    return {"index": job.index, "ok": True, "files": files, "timing": timing, "raster_threads": raster_threads(),
            "sent_at": time.time()}


def record_failure(out: str, index: int, message: str, trace: str | None = None) -> None:
    record = {"index": index, "error": message}
    if trace:
        record["traceback"] = trace
    _write_record(record_path(out, index, failed=True), record)


def _write_record(path: str, record: dict) -> None:
    atomic_write(path, lambda fh: fh.write((json.dumps(record, sort_keys=True) + "\n").encode()))
