"""Running an evaluation's or a sweep's sessions as Ray tasks: on a local Ray instance, or on a
cluster that `ray start --head` began and other machines joined (docs/evaluation.md).

Ray is an optional extra (`pip install .[cluster]`), imported only when this executor runs.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from dcoach.errors import ConfigError
from dcoach.evaluation.executor import Failure, Tally, _raise_signalled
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
        tally = Tally(len(jobs), on_result, on_failure, self.progress)
        references: dict[Any, int] = {}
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
                            message = str(error).strip()
                            tally.failed(Failure(index, jobs[index], self.retries + 1,
                                                 message.splitlines()[-1] if message else type(error).__name__))
                        else:
                            tally.succeeded(result)
        except BaseException as error:
            for reference in references:
                ray.cancel(reference, force=True)
            raise tally.stopped(error) from None
        finally:
            ray.shutdown()
        return tally.results


__all__ = ["RayExecutor", "import_ray"]
