"""Running an evaluation's or a sweep's sessions as Ray tasks: on a local Ray instance, or on a
cluster that `ray start --head` began and other machines joined (docs/evaluation.md).

Ray is an optional extra (`pip install .[cluster]`), imported only when this executor runs.
"""

from __future__ import annotations

import ipaddress
import os
import re
import socket
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from dcoach.errors import ConfigError
from dcoach.evaluation.executor import Failure, Tally, _raise_signalled
from dcoach.stop_signals import on_stop_signals

PROJECT_ROOT = Path(__file__).resolve().parents[2]
"""Where the dcoach and tasks packages are found (the checkout, or site-packages)."""


def import_ray():
    try:
        import ray
    except ImportError:
        raise ConfigError("--executor ray needs Ray: pip install '.[cluster]' (or pip install ray)") from None
    return ray


CONNECT_TIMEOUT = 10.0
"""Seconds to wait for a cluster's address to answer before giving up on it."""
HOST_NAME = re.compile(r"(?=.{1,253}$)[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
                       r"(\.[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*")
"""A DNS host name (labels of letters, digits and inner hyphens)."""


def check_address(address: str, timeout: float = CONNECT_TIMEOUT) -> None:
    """Raise ConfigError unless `address` is 'auto' or HOST:PORT (ray://HOST:PORT for Ray Client)
    and something listens there within `timeout` [s]: ray.init would wait for a wrong one for
    minutes without a word."""
    if address == "auto":
        return
    allowed = "ray:auto or ray:HOST:PORT (HOST a host name or an IP address, PORT 1-65535, e.g. ray:10.0.0.5:6379)"
    host, colon, port = address.removeprefix("ray://").rpartition(":")
    host = host.removeprefix("[").removesuffix("]")  # [::1]:6379
    if not (colon and port.isdigit() and 1 <= int(port) <= 65535):
        raise ConfigError(f"--executor ray:{address}: not HOST:PORT with a port from 1 to 65535; allowed: {allowed}")
    try:
        ipaddress.ip_address(host)
    except ValueError:
        # All digits and dots is a mistyped IPv4 address (999.1.1.1), never a host name.
        if not HOST_NAME.fullmatch(host) or host.replace(".", "").isdigit():
            raise ConfigError(f"--executor ray:{address}: {host!r} is neither a host name nor an IP address; "
                              f"allowed: {allowed}") from None
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as error:
        reason = error.strerror or str(error) or type(error).__name__
        raise ConfigError(f"--executor ray:{address}: no Ray cluster answers there within {timeout:g} s ({reason}); "
                          "start one with `ray start --head` or give its address") from None


class RayExecutor:
    """Each job a Ray task of one CPU. `address` None starts a local Ray instance for the run (with
    `workers` CPUs); 'auto' or HOST:PORT joins a running cluster, whose nodes must have the project
    installed (or this checkout at the same path). A task that raises, or whose worker or node
    dies, is tried again up to `retries` times, then reported as failed."""

    def __init__(self, address: str | None, workers: int, retries: int = 0, progress: bool = True):
        """A cluster's address is checked now (ConfigError if it is malformed or nothing answers)."""
        if address is not None:
            check_address(address)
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


__all__ = ["RayExecutor", "check_address", "import_ray"]
