"""Where a study's designs run: in this process, in local processes, on Dask.

``executor`` is one of

- ``None`` or ``"serial"``: one after the other, in this process;
- ``"processes"``: a pool of local worker processes (``workers`` of them);
- ``"local"``: a Dask ``LocalCluster`` started for the study and gone after
  it (:func:`local_cluster`: 127.0.0.1 only, no dashboard unless asked);
- a ``distributed.Client``: the cluster it is connected to (a remote
  scheduler is used only when the user connects to it).

Tasks are independent and deterministic, so a task lost with a worker is
simply run again elsewhere (Dask does this by itself).
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
from typing import Any, Callable, Iterable, Iterator

from ski_pin.exceptions import InputError

__all__ = ["EXECUTOR_NAMES", "local_cluster", "run_tasks"]

#: The executors a study accepts by name.
EXECUTOR_NAMES = ("serial", "processes", "local")


@contextlib.contextmanager
def local_cluster(workers: int | None = None, dashboard: bool = False) -> Iterator[Any]:
    """A Dask client on a ``LocalCluster`` that listens on 127.0.0.1 only.

    ``workers`` worker processes (default: the CPU count), one thread each;
    no dashboard unless ``dashboard`` (then on 127.0.0.1:8787). Everything is
    shut down when the block ends, so nothing listens afterwards.
    """
    import warnings

    import dask
    from distributed import Client, LocalCluster

    n = int(workers or os.cpu_count() or 1)
    if n < 1:
        raise InputError(f"workers must be >= 1, got {workers}")
    # Dask's nodes always open an HTTP server (on their own host, 127.0.0.1
    # here); without the dashboard it serves no routes at all.
    routes: dict[str, list] = {} if dashboard else {
        "distributed.scheduler.http.routes": [],
        "distributed.worker.http.routes": [],
    }  # fmt: skip
    # The cluster's processes are started with SIGINT ignored (a disposition
    # that a child keeps): the terminal's Ctrl-C reaches the whole process
    # group, and only this process should answer it, by shutting the cluster
    # down, instead of every worker printing its own traceback.
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main_thread else None
    try:
        cluster = _start_cluster(LocalCluster, dask, warnings, routes, n, dashboard)
    finally:
        if main_thread:
            signal.signal(signal.SIGINT, previous)
    client = Client(cluster)
    try:
        yield client
    finally:
        # In order: the workers first (none left to miss a heartbeat), then the
        # client, then the scheduler.
        try:
            cluster.scale(0)
        except Exception:  # noqa: BLE001 - shutting down: nothing to report
            pass
        client.close()
        cluster.close()


def _start_cluster(LocalCluster, dask, warnings, routes, n: int, dashboard: bool):
    """The LocalCluster of :func:`local_cluster` (127.0.0.1, one thread a worker)."""
    with dask.config.set(routes), warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Port 8787 is already in use")
        return LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            scheduler_port=0,
            dashboard_address="127.0.0.1:8787" if dashboard else None,
            # Dask's own logs (a worker's heartbeat failing while the cluster
            # shuts down is logged as an error) stay quiet; ski-pin --debug
            # sets SKI_PIN_DASK_LOGS=1 to see them.
            silence_logs=logging.WARNING
            if os.environ.get("SKI_PIN_DASK_LOGS")
            else logging.CRITICAL,
        )


def _is_dask_client(obj: Any) -> bool:
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - distributed is a dependency
        return False
    return isinstance(obj, Client)


def run_tasks(
    fn: Callable[[Any], Any],
    tasks: Iterable[Any],
    executor: Any = None,
    workers: int | None = None,
) -> Iterator[Any]:
    """``fn(task)`` for every task, yielded as each finishes (any order).

    ``fn`` and the tasks must pickle for ``"processes"`` and Dask.
    """
    tasks = list(tasks)
    if executor is None or executor == "serial":
        for t in tasks:
            yield fn(t)
        return
    if executor == "processes":
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        ctx = multiprocessing.get_context("spawn")
        n = int(workers or os.cpu_count() or 1)
        with ProcessPoolExecutor(max_workers=n, mp_context=ctx) as pool:
            futures = [pool.submit(fn, t) for t in tasks]
            for f in as_completed(futures):
                yield f.result()
        return
    if executor == "local":
        with local_cluster(workers) as client:
            yield from run_tasks(fn, tasks, client)
        return
    if _is_dask_client(executor):
        from distributed import as_completed as dask_completed

        futures = [executor.submit(fn, t, pure=False) for t in tasks]
        for f in dask_completed(futures):
            yield f.result()
        return
    raise InputError(
        f"executor must be None, one of {EXECUTOR_NAMES} or a distributed.Client, "
        f"got {executor!r}"
    )
