"""Where jobs run: a local pool of worker processes, or a Dask distributed cluster.

Both run jobs in long-lived processes, so each process keeps one renderer and
its compiled programs for all of its jobs, and both give each process its
share of the host's cores for llvmpipe's raster threads.

The local pool shares this machine's filesystem: workers read the manifest
and write the files themselves. A Dask cluster need not: the client ships the
manifest and the loaded scene to every worker once, the workers send back the
encoded files, and the client stores them as a local worker would.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from ..errors import ShadeviewError
from .worker import record_failure, render_remote, run_job, set_raster_share, store


def host_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))  # a container or taskset may grant fewer than cpu_count
    except AttributeError:
        return os.cpu_count() or 1


def raster_share(workers_here: int, cores: int | None = None) -> int:
    """Raster threads per worker so that the workers on one host fill its cores without oversubscribing."""
    return max(1, (cores or host_cores()) // max(1, workers_here))


def run_local(manifest_path: str, jobs, keys: dict, workers: int, backend: str, on_done) -> None:
    """Run ``jobs`` on ``workers`` processes; a crashed worker is replaced and its job recorded failed."""
    pending = list(jobs)
    ctx = multiprocessing.get_context("spawn")  # no inherited GL state from the parent
    share = (raster_share(workers),)
    while pending:
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=set_raster_share, initargs=share)
        try:
            futures = {pool.submit(run_job, manifest_path, job, keys[job.index], backend): job for job in pending}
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
            result = _isolated(manifest_path, first, keys[first.index], backend, ctx)
            on_done(result)
            pending = rest


def _isolated(manifest_path, job, key, backend, ctx) -> dict:
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx, initializer=set_raster_share,
                             initargs=(host_cores(),)) as pool:
        try:
            return pool.submit(run_job, manifest_path, job, key, backend).result()
        except BrokenProcessPool:
            return {"index": job.index, "ok": False, "crashed": True, "error": "the worker process crashed on this job"}


def _dask_client(scheduler: str | None, workers: int):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ShadeviewError("--executor dask needs dask: pip install 'shadeview[dask]'") from None
    if scheduler:
        try:
            return Client(scheduler, timeout=30), None
        except (OSError, TimeoutError) as exc:
            raise ShadeviewError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None)
    return Client(cluster), cluster


def _share_cores(client) -> None:
    """Each worker's raster share: its host's cores over the worker threads on that host."""
    info = client.scheduler_info(n_workers=-1)["workers"] if _takes_n_workers(client) else \
        client.scheduler_info()["workers"]
    per_host: dict[str, int] = {}
    for w in info.values():
        per_host[w["host"]] = per_host.get(w["host"], 0) + w.get("nthreads", 1)
    for address, w in info.items():
        client.run(_set_share_on_worker, per_host[w["host"]], workers=[address])


def _takes_n_workers(client) -> bool:
    import inspect

    return "n_workers" in inspect.signature(client.scheduler_info).parameters


def _set_share_on_worker(workers_here: int) -> None:
    set_raster_share(raster_share(workers_here))


def run_dask(manifest, base, jobs, keys: dict, scheduler: str | None, workers: int, backend: str, on_done,
             stats: dict | None = None) -> None:
    """Run ``jobs`` on Dask; the client stores every file.

    ``stats``, when given, receives the one-off shipping of the inputs
    (``scatter_s``, ``payload_bytes``) and each job's cost split (``jobs``).
    """
    from dask.distributed import as_completed as dask_completed

    client, cluster = _dask_client(scheduler, workers)
    try:
        if not client.scheduler_info()["workers"]:
            client.wait_for_workers(1, timeout=60)
        _share_cores(client)
        # Once per worker, not once per job: every worker holds one replica, so
        # a job rescheduled after a worker died finds it on its new worker.
        t0 = time.perf_counter()
        payload = client.scatter([(manifest, base)], broadcast=True)[0]
        if stats is not None:
            import pickle

            stats["scatter_s"] = time.perf_counter() - t0
            stats["payload_bytes"] = len(pickle.dumps((manifest, base), protocol=5))
            stats["workers"] = len(client.scheduler_info()["workers"])
            stats.setdefault("jobs", [])
        futures = {client.submit(render_remote, payload, job, backend, pure=False, retries=1): job for job in jobs}
        for future in dask_completed(list(futures)):
            job = futures.pop(future)
            try:
                result = future.result()
            except Exception as exc:  # noqa: BLE001 - a job whose workers kept dying: recorded failed, the others go on
                message = f"dask: {type(exc).__name__}: {exc}"
                record_failure(manifest.out, job.index, message)
                on_done({"index": job.index, "ok": False, "error": message})
                continue
            finally:
                future.release()
            on_done(_store_result(manifest, base, job, keys[job.index], result, stats))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _store_result(manifest, base, job, key, result: dict, stats: dict | None) -> dict:
    arrived = time.time()
    if not result["ok"]:
        record_failure(manifest.out, job.index, result["error"], result.get("traceback"))
        return {"index": job.index, "ok": False, "error": result["error"]}
    t0 = time.perf_counter()
    try:
        store(manifest, base, job, key, result["files"])
    except ShadeviewError as exc:
        record_failure(manifest.out, job.index, str(exc))
        return {"index": job.index, "ok": False, "error": str(exc)}
    if stats is not None:
        stats["jobs"].append({**result["timing"], "transfer_s": max(0.0, arrived - result["sent_at"]),
                      "write_s": time.perf_counter() - t0, "bytes": sum(len(b) for b in result["files"].values())})
    return {"index": job.index, "ok": True}
