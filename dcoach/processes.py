"""Child processes that end with the process that started them, however it ends (a signal it
handles, one it does not, SIGKILL).

On Linux the kernel does it: a child asks, with prctl(PR_SET_PDEATHSIG), for a signal when its
parent dies, and the request survives exec, so a program we did not write (the rerun server)
is covered too. The signal comes when the *thread* that started the child ends: start children
from a thread that lives as long as they should (the main thread).
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
from collections.abc import Sequence

PR_SET_PDEATHSIG = 1
"""prctl option: the signal to receive when the parent dies (linux/prctl.h)."""

_prctl = ctypes.CDLL(None, use_errno=True).prctl if sys.platform.startswith("linux") else None
# Resolved here, in the parent: between fork and exec the child should do as little as it can.


def die_with_parent(parent_pid: int, signal_number: int = signal.SIGKILL) -> None:
    """In a child of `parent_pid`: have the kernel send it `signal_number` when the parent dies,
    and end at once if the parent is gone already (it died before the request was made). SIGKILL
    by default: a child that handles SIGTERM (a teaching session saves and stops on it) would go
    on working for nobody."""
    if _prctl is not None:
        _prctl(PR_SET_PDEATHSIG, int(signal_number), 0, 0, 0)
    if os.getppid() != parent_pid:
        os._exit(1)


def child_process(args: Sequence[str], **popen: object) -> subprocess.Popen:
    """subprocess.Popen(args, **popen) whose process is killed when this one dies."""
    parent = os.getpid()
    return subprocess.Popen(list(args), preexec_fn=lambda: die_with_parent(parent), **popen)


def end_process(process: subprocess.Popen, timeout: float = 10.0) -> None:
    """Ask `process` to end (SIGTERM), kill it if it has not within `timeout` [s], and reap it."""
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


__all__ = ["child_process", "die_with_parent", "end_process"]
