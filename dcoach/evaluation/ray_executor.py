"""Running an evaluation's or a sweep's sessions as Ray tasks: on a local Ray instance, or on a
cluster that `ray start --head` began and other machines joined (docs/evaluation.md).

Ray is an optional extra (`pip install .[cluster]`), imported only when this executor runs.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from dcoach.errors import ConfigError
from dcoach.evaluation.executor import Failure, JobFailed, Signalled, Stopped, _raise_signalled, progress_bar
from dcoach.session.loop import on_stop_signals

PROJECT_ROOT = Path(__file__).resolve().parents[2]
"""Where the dcoach and tasks packages are found (the checkout, or site-packages)."""


def import_ray():
    try:
        import ray
    except ImportError:
        raise ConfigError("--executor ray needs Ray: pip install '.[cluster]' (or pip install ray)") from None
    return ray


class RayExecutor:
    """Each job a Ray task of one CPU. `address` None starts a local Ray instance for the run (with
    `workers` CPUs); 'auto' or HOST:PORT joins a running cluster, whose nodes must have the project
    installed (or this checkout at the same path). A task that raises, or whose worker or node
    dies, is tried again up to `retries` times, then reported as failed."""

    def __init__(self, address: str | None, workers: int, retries: int = 0, progress: bool = True):
        self.address = address
        self.workers = workers
        self.retries = retries
        self.progress = progress

    def run(self, function: Callable[[Any], Any], jobs: Sequence[Any],
            on_result: Callable[[Any], None] | None = None,
            on_failure: Callable[[Failure], None] | None = None) -> list[Any]:
        ray = import_ray()
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
        runtime_env = {"env_vars": {"PYTHONPATH": os.pathsep.join(
            [str(PROJECT_ROOT)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else [])),
            "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}}
        if self.address is None:
            # Ray starts its workers at nice 15 unless told: beside other busy processes they
            # starved (a few % of a core) and the sweep crawled.
            os.environ.setdefault("RAY_worker_niceness", "0")
            print("ray: starting a local Ray instance; its gRPC servers listen on every network interface (Ray "
                  "binds them so, whatever it is told): on a network you do not trust, use --executor local",
                  file=sys.stderr, flush=True)
            ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False,
                     object_store_memory=200 * 1024 * 1024, runtime_env=runtime_env)
        else:
            ray.init(address=self.address, log_to_driver=False, runtime_env=runtime_env)
        remote = ray.remote(num_cpus=1, max_retries=self.retries, retry_exceptions=True)(function)
        start = time.perf_counter()
        results: list[Any] = []
        finished = 0
        references: dict[Any, int] = {}
        if self.progress:
            progress_bar(0, len(jobs), start)
        try:
            with on_stop_signals(_raise_signalled):
                references = {remote.remote(job): index for index, job in enumerate(jobs)}
                while references:
                    ready, _ = ray.wait(list(references), num_returns=1, timeout=1.0)
                    for reference in ready:
                        index = references.pop(reference)
                        try:
                            result = ray.get(reference)
                        except Exception as error:  # raised on every attempt, or its worker / node lost
                            failure = Failure(index, jobs[index], self.retries + 1,
                                              str(error).strip().splitlines()[-1] if str(error).strip() else
                                              type(error).__name__)
                            if on_failure is None:
                                raise JobFailed(failure) from None
                            on_failure(failure)
                        else:
                            if on_result is not None:
                                on_result(result)
                            results.append(result)
                        finished += 1
                        if self.progress:
                            progress_bar(finished, len(jobs), start)
        except BaseException as error:
            for reference in references:
                ray.cancel(reference, force=True)
            if isinstance(error, Signalled):
                raise Stopped(error.signal_name, len(results)) from None
            raise
        finally:
            ray.shutdown()
        return results


__all__ = ["RayExecutor", "import_ray"]
