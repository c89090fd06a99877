"""Run many independent, picklable tasks; yield their results as they finish.

    for index, result in run_tasks(func, tasks, workers=4):        # processes
    for index, result in run_tasks(func, tasks, scheduler="local"):  # Dask
    for index, result in run_tasks(func, tasks,
                                   scheduler="tcp://10.0.0.5:8786"):  # cluster

`index` is the task's position in `tasks`; results arrive in completion
order, so callers that need the task order sort by it.  Backends:

* ``scheduler=None``: in this process when ``workers <= 1``, else a local
  `concurrent.futures.ProcessPoolExecutor` of `workers` processes;
* ``scheduler="local"``: a `dask.distributed.LocalCluster` of `workers`
  single-threaded worker processes, started and closed here;
* ``scheduler="tcp://HOST:PORT"`` (or any address `dask.distributed.Client`
  accepts): an existing Dask scheduler with its workers
  (`dask scheduler`, `dask worker tcp://HOST:PORT`), on one machine or many.
  The workers must be able to import drake_handover.

On Dask each task is submitted with ``retries``: a task whose worker dies
mid-run is rerun on another worker.  With a `journal` file, every result is
appended to it as one JSON line (``record(index, result)``) the moment it
arrives, so a run that is stopped keeps what had finished.  The results do
not depend on the backend: each task carries everything it needs (its
seeds), nothing is drawn from shared state.

Layer: bottom (imports only the standard library; Dask on demand).
"""

from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

class SchedulerError(RuntimeError):
    """Dask is missing or the scheduler cannot be reached (one line)."""


#: Re-runs of a Dask task whose worker died (or that raised) before the
#: error is raised here.
DEFAULT_RETRIES = 3
#: How long to try reaching an existing scheduler.
CONNECT_TIMEOUT = "30s"


def run_tasks(func: Callable[[Any], Any], tasks: Sequence, *,
              workers: int = 1, scheduler: str | None = None,
              retries: int = DEFAULT_RETRIES,
              journal: Path | None = None,
              record: Callable[[int, Any], dict] | None = None
              ) -> Iterator[tuple[int, Any]]:
    """Yield (index, func(tasks[index])) for every task, as each finishes.

    journal: a file the records are appended to (one JSON object a line,
    flushed per result); record(index, result) -> dict makes them."""
    tasks = list(tasks)
    if journal is not None and record is None:
        raise ValueError("a journal needs record(index, result) -> dict")
    if scheduler is None:
        results = (_serial(func, tasks) if workers <= 1 or len(tasks) <= 1
                   else _process_pool(func, tasks, workers))
    else:
        results = _dask(func, tasks, workers, scheduler, retries)
    out = None if journal is None else open(journal, "a", encoding="utf-8")
    try:
        for index, result in results:
            if out is not None:
                out.write(json.dumps(record(index, result)) + "\n")
                out.flush()
            yield index, result
    finally:
        if out is not None:
            out.close()
        results.close()


def _serial(func, tasks):
    for index, task in enumerate(tasks):
        yield index, func(task)


def _die_with_parent() -> None:
    """A worker's initializer: on Linux, the kernel ends the worker when
    the study's process ends (killed by SIGTERM or SIGKILL, its cleanup
    never runs), instead of leaving it running its hand-over orphaned."""
    import signal
    import sys
    if sys.platform.startswith("linux"):
        import ctypes
        PR_SET_PDEATHSIG = 1
        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(
                PR_SET_PDEATHSIG, signal.SIGTERM)
        except OSError:
            pass


def _process_pool(func, tasks, workers):
    with ProcessPoolExecutor(max_workers=min(workers, len(tasks)),
                             initializer=_die_with_parent) as pool:
        futures = {pool.submit(func, task): i for i, task in enumerate(tasks)}
        try:
            for future in as_completed(futures):
                yield futures[future], future.result()
        finally:
            for future in futures:
                future.cancel()


def _dask(func, tasks, workers, scheduler, retries):
    try:
        from dask.distributed import Client, LocalCluster, as_completed as ac
    except ImportError:
        raise SchedulerError(
            "--scheduler needs Dask: pip install 'drake_handover[dask]'"
        ) from None
    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=max(1, min(workers, len(tasks))),
                               threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as e:
            raise SchedulerError(
                f"--scheduler {scheduler!r}: no Dask scheduler reachable "
                f"there ({' '.join(str(e).split())}); allowed: 'local' or "
                "a running scheduler's address, e.g. tcp://HOST:8786"
            ) from None
    try:
        # pure=False: equal tasks are still run (and counted) separately.
        futures = client.map(func, tasks, pure=False, retries=retries)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for future in ac(futures):
                yield index[future.key], future.result()
        finally:
            client.cancel([f for f in futures if not f.done()])
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
