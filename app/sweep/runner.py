"""Run a sweep's tasks: a local process pool by default, a Dask cluster with a scheduler address.

Both run the same `run_task`; results come back to this process, which stores
each one in its task's folder as it arrives (so the output folder lives on this
machine only). Finished tasks (a folder with metrics.json) are read back
instead of run, so a stopped sweep resumes; a failed or lost task is recorded
with its error and the sweep goes on.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from app.sweep.tasks import Task, TaskResult, load_result, run_task, store_result

POLL_S = 0.2  # how often a wait wakes up to look at the stop flag


@dataclass(frozen=True, slots=True)
class Progress:
    done: int  # finished fine, this run or an earlier one
    failed: int
    remaining: int
    total: int
    skipped: int  # read back from an earlier run
    elapsed_s: float
    eta_s: float | None  # None until a task of this run has finished


@dataclass
class SweepOutcome:
    results: dict[str, TaskResult] = field(default_factory=dict)  # by task key
    ran: int = 0
    skipped: int = 0
    stopped: bool = False

    @property
    def failed(self) -> int:
        return sum(1 for r in self.results.values() if r.status != "ok")


class Pool(Protocol):
    def submit(self, task: Task) -> Any: ...
    def wait(self, pending: set[Any], timeout_s: float) -> tuple[set[Any], set[Any]]: ...
    def close(self, cancel: bool) -> None: ...


class LocalPool:
    """Worker processes started fresh ("spawn"): safe from a Qt process and the same on Windows."""

    def __init__(self, workers: int) -> None:
        self._executor = cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))

    def submit(self, task: Task) -> cf.Future[TaskResult]:
        return self._executor.submit(run_task, task)

    def wait(self, pending: set[Any], timeout_s: float) -> tuple[set[Any], set[Any]]:
        done, rest = cf.wait(pending, timeout=timeout_s, return_when=cf.FIRST_COMPLETED)
        return set(done), set(rest)

    def close(self, cancel: bool) -> None:
        # Stopped: drop the queue and return at once; the runs under way end in their processes, unrecorded.
        self._executor.shutdown(wait=not cancel, cancel_futures=cancel)


class DaskPool:
    """A `dask.distributed.Client` on a scheduler (`tcp://host:8786`) or on a cluster object."""

    def __init__(self, scheduler: object) -> None:
        from distributed import Client

        try:
            self._client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as error:
            raise ValueError(f"cannot reach the Dask scheduler at {scheduler}: {error}") from None
        self._futures: list[Any] = []

    def submit(self, task: Task) -> Any:
        future = self._client.submit(run_task, task, key=f"slamdesk-sweep-{task.key}", pure=False, retries=0)
        self._futures.append(future)
        return future

    def wait(self, pending: set[Any], timeout_s: float) -> tuple[set[Any], set[Any]]:
        from distributed import wait

        try:
            done, rest = wait(list(pending), timeout=timeout_s, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return set(), pending
        return set(done), set(rest)

    def close(self, cancel: bool) -> None:
        if cancel and self._futures:
            self._client.cancel(self._futures)
        self._client.close()


def open_pool(workers: int | None = None, scheduler: object | None = None) -> Pool:
    if scheduler is not None:
        return DaskPool(scheduler)
    count = workers if workers is not None else (os.cpu_count() or 1)
    if count < 1:
        raise ValueError(f"--workers: expected at least 1, got {count}")
    return LocalPool(count)


def run_sweep(tasks: Iterable[Task], out_dir: Path, workers: int | None = None, scheduler: object | None = None,
              progress: Callable[[Progress], None] | None = None,
              on_result: Callable[[Task, TaskResult], None] | None = None,
              stop: threading.Event | None = None) -> SweepOutcome:
    """Run every unfinished task; `on_result` and `progress` are called in this thread as results arrive."""
    todo = list(tasks)
    outcome = SweepOutcome()
    tracker = _Tracker(len(todo), progress)
    pending_tasks: list[Task] = []
    for task in todo:
        cached = load_result(task, out_dir)
        if cached is None:
            pending_tasks.append(task)
            continue
        outcome.results[task.key], outcome.skipped = cached, outcome.skipped + 1
        tracker.finished(cached, ran=False)
        if on_result is not None:
            on_result(task, cached)
    tracker.report()
    if pending_tasks and not (stop is not None and stop.is_set()):
        _run_pending(pending_tasks, out_dir, open_pool(workers, scheduler), outcome, tracker, on_result, stop)
    return outcome


def _run_pending(tasks: list[Task], out_dir: Path, pool: Pool, outcome: SweepOutcome, tracker: _Tracker,
                 on_result: Callable[[Task, TaskResult], None] | None, stop: threading.Event | None) -> None:
    cancel = True
    try:
        by_future = {pool.submit(task): task for task in tasks}
        pending = set(by_future)
        while pending:
            if stop is not None and stop.is_set():
                outcome.stopped = True
                return
            done, pending = pool.wait(pending, POLL_S)
            for future in done:
                task = by_future[future]
                result = _result_of(future, task)
                store_result(task, result, out_dir)
                outcome.results[task.key], outcome.ran = result, outcome.ran + 1
                tracker.finished(result, ran=True)
                if on_result is not None:
                    on_result(task, result)
            if done:
                tracker.report()
        cancel = False
    finally:
        pool.close(cancel)


def _result_of(future: Any, task: Task) -> TaskResult:
    """The task's result; a worker that died or a lost task is a failed result too."""
    try:
        result = future.result()
    except Exception as error:  # BrokenProcessPool, distributed's KilledWorker, CancelledError, ...
        return TaskResult(task.key, "failed", error=f"{type(error).__name__}: {error}")
    if not isinstance(result, TaskResult):
        return TaskResult(task.key, "failed", error=f"the worker returned {type(result).__name__}")
    return result


class _Tracker:
    """Counts for the progress callback; the ETA uses this run's pace, not the read-back tasks."""

    def __init__(self, total: int, callback: Callable[[Progress], None] | None) -> None:
        self.total, self.callback = total, callback
        self.done = self.failed = self.skipped = self.ran = 0
        self.start = time.perf_counter()

    def finished(self, result: TaskResult, ran: bool) -> None:
        if result.status == "ok":
            self.done += 1
        else:
            self.failed += 1
        self.ran += ran
        self.skipped += not ran

    def report(self) -> None:
        if self.callback is None:
            return
        elapsed = time.perf_counter() - self.start
        remaining = self.total - self.done - self.failed
        eta = elapsed / self.ran * remaining if self.ran else None
        self.callback(Progress(self.done, self.failed, remaining, self.total, self.skipped, elapsed, eta))
