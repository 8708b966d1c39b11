"""Running many independent jobs (an evaluation's sessions) on worker processes, with one progress
bar, stopped whole by Ctrl-C or SIGTERM.

`LocalExecutor` is the process pool of this machine; another executor (a cluster's) offers the
same `run`.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Protocol, TypeVar

from dcoach.session.loop import on_stop_signals

Job = TypeVar("Job")
Result = TypeVar("Result")


class Stopped(Exception):
    """SIGINT or SIGTERM stopped the jobs; `signal_name` says which, `done` how many had finished."""

    def __init__(self, signal_name: str, done: int):
        super().__init__(f"stopped by {signal_name} after {done} jobs")
        self.signal_name, self.done = signal_name, done


class Signalled(Exception):
    """SIGINT or SIGTERM arrived (in this process, or a job reports it reached its worker)."""

    def __init__(self, signal_name: str):
        super().__init__(signal_name)
        self.signal_name = signal_name


def _raise_signalled(signal_name: str) -> None:
    raise Signalled(signal_name)


def progress_bar(done: int, total: int, start: float, what: str = "sessions") -> None:
    """One line, redrawn: [####----] done/total, wall seconds so far."""
    width = 30
    filled = int(width * done / total)
    print(f"\r[{'#' * filled}{'-' * (width - filled)}] {done}/{total} {what}, {time.perf_counter() - start:.0f} s",
          end="" if done < total else "\n", flush=True)


class Executor(Protocol):
    def run(self, function: Callable[[Job], Result], jobs: Sequence[Job],
            on_result: Callable[[Result], None] | None = None) -> list[Result]:
        """function(job) for every job; the results in the order they finished. Raises Stopped on
        SIGINT or SIGTERM (every job is stopped), or a job's own error (the others are stopped)."""


def kill_workers() -> None:
    """Kill the worker processes. Asking them to stop would not do: a session in a worker treats
    SIGTERM as "stop and save", and the worker then takes the next job."""
    for child in multiprocessing.active_children():
        child.kill()
    for child in multiprocessing.active_children():
        child.join()


class LocalExecutor:
    """`workers` processes of this machine (spawned: each imports the project afresh).

    concurrent.futures, not multiprocessing.Pool: a Pool whose worker was killed while it waited
    for a job can hang for ever on shutdown (the queue's lock dies with it)."""

    def __init__(self, workers: int, progress: bool = True):
        self.workers = workers
        self.progress = progress

    def run(self, function: Callable[[Job], Result], jobs: Sequence[Job],
            on_result: Callable[[Result], None] | None = None) -> list[Result]:
        start = time.perf_counter()
        results: list[Result] = []
        if self.progress:
            progress_bar(0, len(jobs), start)
        pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"))
        try:
            with on_stop_signals(_raise_signalled):
                for future in as_completed([pool.submit(function, job) for job in jobs]):
                    result = future.result()
                    if on_result is not None:
                        on_result(result)  # may raise Signalled: a signal that reached a worker alone
                    results.append(result)
                    if self.progress:
                        progress_bar(len(results), len(jobs), start)
        except BaseException as error:
            kill_workers()
            pool.shutdown(wait=True, cancel_futures=True)
            if isinstance(error, Signalled):
                raise Stopped(error.signal_name, len(results)) from None
            raise
        pool.shutdown()
        return results


__all__ = ["Executor", "LocalExecutor", "Signalled", "Stopped", "kill_workers", "progress_bar"]
