"""Running many independent jobs (an evaluation's sessions) on worker processes, with one progress
bar, stopped whole by Ctrl-C or SIGTERM.

`LocalExecutor` runs them on this machine's processes; `dcoach.evaluation.ray_executor.RayExecutor`
on a Ray cluster (or a local Ray instance), with the same `run`.
"""

from __future__ import annotations

import multiprocessing
import os
import time
import traceback
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import wait
from typing import Any, Protocol, TypeVar

from dcoach.errors import ConfigError
from dcoach.processes import die_with_parent
from dcoach.stop_signals import on_stop_signals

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
    """One line, redrawn: [####----] done/total, wall seconds so far and an estimate of those left."""
    width = 30
    filled = int(width * done / total)
    elapsed = time.perf_counter() - start
    left = f", about {elapsed / done * (total - done):.0f} s left" if 0 < done < total else ""
    print(f"\r[{'#' * filled}{'-' * (width - filled)}] {done}/{total} {what}, {elapsed:.0f} s{left}   ",
          end="" if done < total else "\n", flush=True)


class Executor(Protocol):
    """Runs independent jobs: `LocalExecutor` on this machine's processes, `RayExecutor` on Ray."""

    def run(self, function: Callable[[Job], Result], jobs: Sequence[Job],
            on_result: Callable[[Result], None] | None = None,
            on_failure: Callable[["Failure"], None] | None = None) -> list[Result]:
        """function(job) for every job; the results in the order they finished (see LocalExecutor.run)."""


@dataclass(frozen=True)
class Failure:
    """A job that failed on every attempt: its error, or how its worker died."""

    index: int
    """The job's place in the list given to `run`."""
    job: Any
    attempts: int
    error: str


class JobFailed(Exception):
    """A job failed on every attempt and no `on_failure` was given."""

    def __init__(self, failure: Failure):
        super().__init__(failure.error)
        self.failure = failure


class Tally:
    """What an executor does as its jobs end, whichever executor: on_result and the results,
    on_failure (or JobFailed without it), and the progress bar."""

    def __init__(self, total: int, on_result: Callable[[Any], None] | None,
                 on_failure: Callable[[Failure], None] | None, progress: bool):
        self.total, self.on_result, self.on_failure, self.progress = total, on_result, on_failure, progress
        self.start = time.perf_counter()
        self.results: list[Any] = []
        self.finished = 0
        if progress:
            progress_bar(0, total, self.start)

    def succeeded(self, result: Any) -> None:
        if self.on_result is not None:
            self.on_result(result)  # may raise Signalled: a signal that reached a worker alone
        self.results.append(result)
        self._ended()

    def failed(self, failure: Failure) -> None:
        """A job that failed on every attempt."""
        if self.on_failure is None:
            raise JobFailed(failure)
        self.on_failure(failure)
        self._ended()

    def _ended(self) -> None:
        self.finished += 1
        if self.progress:
            progress_bar(self.finished, self.total, self.start)

    def stopped(self, error: BaseException) -> BaseException:
        """The exception to raise for `error`, which ended the run early: Stopped for a signal."""
        return Stopped(error.signal_name, len(self.results)) if isinstance(error, Signalled) else error


def _serve(function: Callable[[Any], Any], connection, parent_pid: int) -> None:
    """A worker: run function(job) for each (index, job) received; send (index, ok, result or error).
    It is killed when the process that started it dies, however that dies: a job can run for minutes
    after its result can no longer be sent."""
    die_with_parent(parent_pid)
    while True:
        try:
            message = connection.recv()
        except EOFError:
            return
        if message is None:
            return
        index, job = message
        try:
            connection.send((index, True, function(job)))
        except Exception as error:  # the job's own error: reported, and the worker goes on
            connection.send((index, False, "".join(traceback.format_exception_only(type(error), error)).strip()))


class _Worker:
    """A spawned process that runs jobs one at a time (it imports the project once, not per job)."""

    def __init__(self, context, function: Callable[[Any], Any]):
        self.connection, child = context.Pipe()
        self.process = context.Process(target=_serve, args=(function, child, os.getpid()), daemon=True)
        self.process.start()
        child.close()
        self.index: int | None = None
        """The job it runs (None: idle)."""

    def give(self, index: int, job: Any) -> None:
        self.index = index
        self.connection.send((index, job))

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join()
        self.connection.close()


def kill_workers() -> None:
    """Kill every child process (asking would not do: a session in a worker treats SIGTERM as
    "stop and save", and the worker would then take the next job)."""
    for child in multiprocessing.active_children():
        child.kill()
    for child in multiprocessing.active_children():
        child.join()


class LocalExecutor:
    """`workers` processes of this machine (spawned: each imports the project afresh), each running
    jobs one after another. A job that raises, or whose worker dies (killed, out of memory), is
    tried again up to `retries` times (its worker replaced), then reported as failed."""

    def __init__(self, workers: int, retries: int = 0, progress: bool = True):
        if workers < 1 or retries < 0:
            raise ValueError(f"workers must be >= 1 and retries >= 0, got {workers}, {retries}")
        self.workers = workers
        self.retries = retries
        self.progress = progress

    def run(self, function: Callable[[Job], Result], jobs: Sequence[Job],
            on_result: Callable[[Result], None] | None = None,
            on_failure: Callable[[Failure], None] | None = None) -> list[Result]:
        """function(job) for every job (function must be importable: a module's top-level function);
        the results in the order they finished. on_result(result) is called as each arrives (it may
        raise Signalled); a job that failed on every attempt goes to on_failure, or, without it,
        stops every job and raises JobFailed. SIGINT or SIGTERM stops every job and raises Stopped."""
        context = multiprocessing.get_context("spawn")
        pending = deque(range(len(jobs)))
        attempts = [0] * len(jobs)
        tally = Tally(len(jobs), on_result, on_failure, self.progress)
        workers: list[_Worker] = []
        try:
            with on_stop_signals(_raise_signalled):
                workers = [_Worker(context, function) for _ in range(min(self.workers, len(jobs)))]
                while tally.finished < len(jobs):
                    for worker in workers:
                        if worker.index is None and pending:
                            index = pending.popleft()
                            attempts[index] += 1
                            worker.give(index, jobs[index])
                    busy = [worker for worker in workers if worker.index is not None]
                    ready = set(wait([w.connection for w in busy] + [w.process.sentinel for w in busy], timeout=1.0))
                    for position, worker in enumerate(workers):
                        if worker.index is None or not (worker.connection in ready or worker.process.sentinel in ready):
                            continue
                        index, worker.index = worker.index, None
                        try:
                            _, ok, payload = worker.connection.recv()
                        except (EOFError, OSError):  # the worker died with the job
                            worker.process.join()
                            ok, payload = False, f"its worker process died (exit code {worker.process.exitcode})"
                            worker.kill()
                            workers[position] = _Worker(context, function)
                        if ok:
                            tally.succeeded(payload)
                        elif attempts[index] <= self.retries:
                            pending.appendleft(index)
                        else:
                            tally.failed(Failure(index, jobs[index], attempts[index], payload))
        except BaseException as error:
            for worker in workers:
                worker.kill()
            kill_workers()
            raise tally.stopped(error) from None
        for worker in workers:
            worker.connection.send(None)
            worker.process.join(timeout=10)
            worker.kill()
        return tally.results


def make_executor(spec: str, workers: int, retries: int = 0, progress: bool = True):
    """'local' -> LocalExecutor; 'ray' (a local instance), 'ray:auto' or 'ray:HOST:PORT' -> RayExecutor."""
    if spec == "local":
        return LocalExecutor(workers, retries=retries, progress=progress)
    if spec == "ray" or spec.startswith("ray:"):
        address = spec[len("ray:"):] or None
        from dcoach.evaluation.ray_executor import RayExecutor
        return RayExecutor(address, workers, retries=retries, progress=progress)
    raise ConfigError(f"unknown executor {spec!r}; allowed: local, ray (a local Ray instance), ray:auto or "
                      "ray:HOST:PORT (a running cluster)")


__all__ = ["Executor", "Failure", "JobFailed", "LocalExecutor", "Signalled", "Stopped", "kill_workers", "make_executor",
           "progress_bar"]
