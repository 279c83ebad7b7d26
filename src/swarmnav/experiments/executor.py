"""Where many runs run: one executor for every multi-run command (compare, paper, stress, sweep,
tune), on this machine or on a Dask cluster (docs/cluster.md).

- ``scheduler=None``: this machine. Up to :data:`CLUSTER_FROM` jobs run on a plain process pool
  (or in this process with one worker); more start a ``dask.distributed`` ``LocalCluster`` of
  processes. The cluster costs about 2.2 s more than the pool per batch here, whatever its size
  (``benchmarks/executor.py``: 4, 16 and 64 short runs took 0.72, 0.78, 0.80 s on the pool and
  3.08, 3.20, 2.78 s on the cluster, 2 workers), so it only pays where that is a few per cent of
  the batch: ``swarmnav paper``'s 200 runs (about 30 s) stay on the pool.
- ``scheduler="tcp://HOST:PORT"``: the running Dask cluster at that address; its workers need
  swarmnav installed (the same version: results are the same bit for bit wherever they run).

Jobs are functions of one picklable argument. :meth:`Executor.run` yields each job's index and
outcome as it completes, so that a caller can keep every finished result even if the batch is
interrupted, and a job that raises yields its exception instead of ending the batch. A job lost
with a worker that died is run again elsewhere (Dask's own rescheduling).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

from swarmnav.core.interrupt import hold_ctrl_c, stoppable

# more jobs than this on this machine run on a LocalCluster; fewer on a process pool (see above)
CLUSTER_FROM = 256


@dataclass(frozen=True)
class Outcome:
    """One finished job: its index in the batch, and its value or the exception it raised."""

    index: int
    value: Any = None
    error: BaseException | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


class SchedulerError(ValueError):
    """The ``--scheduler`` address could not be reached."""


def check_scheduler(address: str | None, timeout: float = 10.0) -> None:
    """Raise :class:`SchedulerError` unless the Dask scheduler at ``address`` answers (None: this
    machine, nothing to check); commands call it before they make anything."""
    if address is None:
        return
    from dask.distributed import Client

    try:
        Client(address, timeout=timeout).close()
    except (OSError, TimeoutError, ValueError) as exc:
        raise SchedulerError(f"--scheduler: cannot reach {address} ({exc})") from exc


class Executor:
    """Runs batches of jobs (see the module's docstring for where).

    Args:
        scheduler: a Dask scheduler's address, or None for this machine.
        workers: processes on this machine (default: its cores; 1 runs in this process).
        cluster_from: on this machine, batches of more jobs than this use a LocalCluster.
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None, cluster_from: int = CLUSTER_FROM):
        self.scheduler = scheduler
        self.workers = workers
        self.cluster_from = cluster_from

    def where(self, jobs: int) -> str:
        """Which backend a batch of ``jobs`` jobs uses: ``"in-process"``, ``"process-pool"``,
        ``"local-cluster"`` or ``"scheduler"``."""
        if self.scheduler is not None:
            return "scheduler"
        workers = self.workers or os.cpu_count() or 1
        if workers <= 1 or jobs <= 1:
            return "in-process"
        return "local-cluster" if jobs > self.cluster_from else "process-pool"

    def run(self, job: Callable[[Any], Any], arguments: Sequence[Any]) -> Iterator[Outcome]:
        """Run ``job`` on each argument; yields outcomes as jobs complete (in any order)."""
        where = self.where(len(arguments))
        if where == "in-process":
            for k, argument in enumerate(arguments):
                try:
                    yield Outcome(k, job(argument))
                except Exception as exc:  # a failing run is an outcome, not the end of the batch
                    yield Outcome(k, error=exc)
        elif where == "process-pool":
            workers = min(self.workers or os.cpu_count() or 1, len(arguments))
            with ProcessPoolExecutor(max_workers=workers, initializer=hold_ctrl_c) as pool:
                futures = {pool.submit(job, a): k for k, a in enumerate(arguments)}
                try:
                    for future in _waiting(as_completed(futures)):
                        yield _outcome(futures[future], future)
                finally:
                    for future in futures:
                        future.cancel()
        else:
            yield from self._run_dask(job, arguments, where)

    def _run_dask(self, job, arguments, where) -> Iterator[Outcome]:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import as_completed as dask_completed

        cluster = None
        if where == "local-cluster":
            workers = min(self.workers or os.cpu_count() or 1, len(arguments))
            # silence_logs: Dask's own warnings at shutdown ("Worker process still alive ... killing")
            # are about its housekeeping, not the runs, whose errors come back as outcomes
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)  # fmt: skip
            client = Client(cluster)
        else:
            try:
                client = Client(self.scheduler, timeout=10)
            except (OSError, TimeoutError, ValueError) as exc:
                raise SchedulerError(f"--scheduler: cannot reach {self.scheduler} ({exc})") from exc
        try:
            # pure=False: every job runs, even two with equal arguments; retries: a job whose
            # worker died is run again on another
            futures = client.map(job, list(arguments), pure=False, retries=2)
            index = {f.key: k for k, f in enumerate(futures)}
            try:
                for future in _waiting(dask_completed(futures)):
                    yield _outcome(index[future.key], future)
            finally:
                client.cancel(futures)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


def _waiting(completed: Iterator) -> Iterator:
    """The futures of ``completed`` as they finish; a Ctrl-C may stop the wait for the next one
    (swarmnav.core.interrupt), but not the caller's work on the one before it."""
    while True:
        with stoppable():
            future = next(completed, None)
        if future is None:
            return
        yield future


def _outcome(k: int, future) -> Outcome:
    try:
        return Outcome(k, future.result())
    except Exception as exc:
        return Outcome(k, error=exc)
