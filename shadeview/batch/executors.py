"""Where jobs run: a local pool of worker processes, or a Dask distributed cluster.

Both call ``worker.run_job`` in long-lived processes, so each process keeps
one renderer and its compiled programs for all of its jobs.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from ..errors import ShadeviewError
from .worker import run_job


def run_local(manifest_path: str, jobs, workers: int, backend: str, on_done) -> None:
    """Run ``jobs`` on ``workers`` processes; a crashed worker is replaced and its job recorded failed."""
    pending = list(jobs)
    ctx = multiprocessing.get_context("spawn")  # no inherited GL state from the parent
    while pending:
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
        try:
            futures = {pool.submit(run_job, manifest_path, job, backend): job for job in pending}
            pending = []
            broken = False
            for future in as_completed(futures):
                job = futures[future]
                try:
                    on_done(future.result())
                except BrokenProcessPool:
                    broken = True
                    pending.append(job)
        except KeyboardInterrupt:
            pool.shutdown(wait=True, cancel_futures=True)  # finish the jobs in flight, start no more
            raise
        pool.shutdown(wait=True)
        if broken:
            # One job took its process down and the pool with it: run the
            # survivors again one at a time in fresh pools to find it.
            first, *rest = sorted(pending, key=lambda j: j.index)
            result = _isolated(manifest_path, first, backend, ctx)
            on_done(result)
            pending = rest


def _isolated(manifest_path, job, backend, ctx) -> dict:
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        try:
            return pool.submit(run_job, manifest_path, job, backend).result()
        except BrokenProcessPool:
            return {"index": job.index, "ok": False, "crashed": True, "error": "the worker process crashed on this job"}


def run_dask(manifest_path: str, jobs, scheduler: str | None, workers: int, backend: str, on_done) -> None:
    try:
        from dask.distributed import Client, LocalCluster, as_completed as dask_completed
    except ImportError:
        raise ShadeviewError("--executor dask needs dask: pip install 'shadeview[dask]'") from None
    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout=30)
        except (OSError, TimeoutError) as exc:
            raise ShadeviewError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
        client = Client(cluster)
    try:
        futures = {client.submit(run_job, manifest_path, job, backend, pure=False, retries=1): job for job in jobs}
        for future in dask_completed(list(futures)):
            try:
                on_done(future.result())
            except Exception as exc:  # a worker lost twice over: the job is recorded failed
                on_done({"index": futures[future].index, "ok": False, "error": f"dask: {exc}"})
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
