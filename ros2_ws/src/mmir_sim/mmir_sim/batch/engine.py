"""Map pure functions over items, serially or as Dask tasks, results in the items' order.

A task is ``function(item, *shared)``: a module-level function of plain data
(so that it pickles by name), whose result depends on its arguments only.
``shared`` values (a campaign's runs, say) are sent to each worker once
(``Client.scatter(..., broadcast=True)``), not with every task; tasks must
not change them. Items are grouped into chunks, a few per worker, so that
Dask's per-task cost (2-4 ms through two local workers, 0.7 ms at the
scheduler itself, docs/scaling.md) stays small beside model runs of a few
milliseconds. Results are those of a serial run to the
last digit: the same functions on the same data in the same compiled code.

Workers load the user's effect files (paths sent with every task, loaded
once per worker process) and the model's compiled kernel from numba's
cache, which is filled in this process before any worker starts (numba's
cache is not safe against processes compiling at once, docs/model.md).
Local workers are forked from this process once it has loaded the kernel,
so they start with it in memory: two start in 0.1-0.6 s, against 1.5 s
for Dask's default of starting fresh interpreters that import everything again.
Forking is only safe while no other thread of this process can hold a lock
(a process that had other threads, such as a test runner after earlier tests,
hung starting its workers), so elsewhere the workers start fresh.
Only the cluster and the task plumbing are Dask's; this module adds the
chunking, the effect files and the progress line, which Dask has no notion of.
"""

from __future__ import annotations

import math
import os
import threading
import time
from pathlib import Path
from typing import Protocol

from . import worker

CHUNKS_PER_WORKER = 4  # chunks per worker: load balance against per-task cost
MIN_TASK_S = 0.05  # work a chunk should carry, where an item's cost is known (s)
PROGRESS_PERIOD_S = 1.0  # at most one progress line per this many seconds (and the last)


class Batch(Protocol):
    """What the analysis and the sweeps need of a batch."""

    workers: int

    def share(self, value): ...

    def map(
        self,
        function,
        items,
        *shared,
        progress=None,
        chunk: int | None = None,
        item_seconds: float | None = None,
    ) -> list: ...

    def close(self) -> None: ...


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def chunk_size(count: int, workers: int, item_seconds: float | None = None) -> int:
    """Items per task: CHUNKS_PER_WORKER tasks per worker, each at least MIN_TASK_S of work.

    Where the tasks must be fewer to carry MIN_TASK_S each, their number stays a multiple of
    the workers' (64 runs of 4.3 ms on 2 workers: 4 tasks of 16, not 5 of 12 and one of 4,
    which leaves one worker idle for a task's length at the end); where the work does not
    fill one such task per worker, some workers stay idle rather than the scheduler paying
    for tasks too small to be worth sending.

    item_seconds: the estimated cost of one item, if known.
    """
    tasks = CHUNKS_PER_WORKER * workers
    if item_seconds:
        affordable = max(1, int(count * item_seconds / MIN_TASK_S))
        if affordable >= workers:
            affordable = affordable // workers * workers
        tasks = min(tasks, affordable)
    return max(1, min(math.ceil(count / tasks), count))


def _chunks(items: list, size: int) -> list[list]:
    return [items[i : i + size] for i in range(0, len(items), size)]


class _Reporter:
    """Calls progress(done, total) at most once per PROGRESS_PERIOD_S, and at the end."""

    def __init__(self, progress, total: int, clock=time.monotonic):
        self.progress, self.total, self.clock = progress, total, clock
        self.last = -math.inf
        self.done = 0

    def add(self, count: int) -> None:
        self.done += count
        now = self.clock()
        if self.progress and (self.done == self.total or now - self.last >= PROGRESS_PERIOD_S):
            self.last = now
            self.progress(self.done, self.total)


class SerialBatch:
    """Every task here, one after another: --workers 1, and the library's default."""

    workers = 1

    def share(self, value):
        """The value itself (nothing to send)."""
        return value

    def map(
        self,
        function,
        items,
        *shared,
        progress=None,
        chunk: int | None = None,
        item_seconds: float | None = None,
    ) -> list:
        """[function(item, *shared) for item in items]; progress(done, total) as it goes."""
        reporter = _Reporter(progress, len(items))
        out = []
        for item in items:
            out.append(function(item, *shared))
            reporter.add(1)
        return out

    def close(self) -> None:
        """Nothing to stop."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class DaskBatch:
    """Tasks on a Dask cluster: a local one this batch started, or an existing scheduler's."""

    def __init__(self, client, cluster=None, effect_files=()):
        self.client = client
        self.cluster = cluster
        self.effect_files = tuple(str(Path(p).resolve()) for p in effect_files)
        self.workers = max(
            1, sum(w['nthreads'] for w in client.scheduler_info()['workers'].values())
        )

    def share(self, value):
        """A future of value, held by every worker (sent once to each)."""
        return self.client.scatter(value, broadcast=True, hash=False)

    def map(
        self,
        function,
        items,
        *shared,
        progress=None,
        chunk: int | None = None,
        item_seconds: float | None = None,
    ) -> list:
        """[function(item, *shared) for item in items], computed by the workers.

        chunk: items per task (default chunk_size's, from item_seconds if given).
        """
        from distributed import as_completed

        items = list(items)
        chunks = _chunks(items, chunk or chunk_size(len(items), self.workers, item_seconds))
        futures = [
            self.client.submit(
                worker.run_chunk, function, self.effect_files, part, *shared, pure=False
            )
            for part in chunks
        ]
        reporter = _Reporter(progress, len(items))
        results = {}
        for future, part in as_completed(futures, with_results=True):  # raises a task's error
            results[future.key] = part
            reporter.add(len(part))
        return [result for future in futures for result in results[future.key]]

    def close(self) -> None:
        """Disconnect; stop the local cluster if this batch started it."""
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def local_cluster(workers: int, effect_files=()) -> DaskBatch:
    """A batch on a new local cluster of `workers` processes, one thread each, on loopback."""
    import logging
    import warnings

    import dask
    from distributed import Client, LocalCluster

    method = 'fork' if hasattr(os, 'fork') and threading.active_count() == 1 else 'spawn'
    worker.warm_kernel()  # fill numba's cache before any worker process starts
    with (
        warnings.catch_warnings(),
        dask.config.set({'distributed.worker.multiprocessing-method': method}),
    ):
        warnings.simplefilter('ignore')  # "port in use" for dashboards we do not start
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host='127.0.0.1',
            dashboard_address=None,
            worker_dashboard_address=None,
            silence_logs=logging.ERROR,
        )
    return DaskBatch(Client(cluster), cluster, effect_files)


def open_batch(
    workers: int | None = None, scheduler: str | None = None, effect_files=()
) -> SerialBatch | DaskBatch:
    """A batch: serial, a local cluster, or the Dask cluster of an existing scheduler.

    Serial for one worker; else a local cluster of `workers` processes
    (default one per core), or the cluster whose scheduler is at `scheduler`.
    ValueError for a worker count below 1 or a scheduler that cannot be reached.
    """
    if workers is not None and workers < 1:
        raise ValueError(f'--workers must be >= 1, got {workers}')
    if scheduler is None and (workers or default_workers()) == 1:
        return SerialBatch()
    if scheduler is None:
        return local_cluster(workers or default_workers(), effect_files)
    from distributed import Client

    worker.warm_kernel()
    try:
        client = Client(scheduler, timeout=10)
    except OSError as error:
        raise ValueError(f'--scheduler {scheduler}: cannot reach it ({error})') from None
    return DaskBatch(client, effect_files=effect_files)
