"""Process trees for the tests that check that children end with their parent: who is below a
process, whether a process still runs, and a context manager that ends whatever a test started."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

from sockets import descendants

DEADLINE = 60.0
"""How long a process may take to end [s]: generous, for a busy machine; polled, so a quick end is quick."""


def identity(pid: int) -> tuple[int, str] | None:
    """(pid, start time) while `pid` runs (a zombie counts as ended), so that a reused pid is not taken for it."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return None if fields[0] in ("Z", "X") else (pid, fields[19])


def running(process: tuple[int, str]) -> bool:
    return identity(process[0]) == process


def tree(root_pid: int) -> set[tuple[int, str]]:
    """Every running process below `root_pid` (not itself)."""
    return {found for pid in descendants(root_pid) - {root_pid} if (found := identity(pid)) is not None}


def wait_until_ended(processes: set[tuple[int, str]], deadline: float = DEADLINE) -> set[tuple[int, str]]:
    """Poll until none of `processes` runs or `deadline` seconds pass; those still running."""
    end = time.monotonic() + deadline
    while (alive := {process for process in processes if running(process)}) and time.monotonic() < end:
        time.sleep(0.2)
    return alive


def wait_for_tree(root_pid: int, count: int, deadline: float = DEADLINE, match: str = "") -> set[tuple[int, str]]:
    """Poll until at least `count` processes below `root_pid` run (whose command line holds `match`)."""
    end = time.monotonic() + deadline
    while True:
        found = {process for process in tree(root_pid)
                 if match in Path(f"/proc/{process[0]}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")}
        if len(found) >= count or time.monotonic() > end:
            return found
        time.sleep(0.2)


@contextlib.contextmanager
def started(args: list[str], **popen) -> Iterator[tuple[subprocess.Popen, set[tuple[int, str]]]]:
    """Popen(args) and the set of its descendants, which the test adds to as it sees them; on the way
    out, the process and every one of them still running is killed, whatever the test found. The
    process starts with SIGHUP at its default, as from a terminal (a suite run under nohup would
    pass on SIGHUP ignored), before any `preexec_fn` of the test's own."""
    own = popen.pop("preexec_fn", None)

    def as_from_a_terminal() -> None:
        signal.signal(signal.SIGHUP, signal.SIG_DFL)
        if own is not None:
            own()
    process = subprocess.Popen(args, preexec_fn=as_from_a_terminal, **popen)
    seen: set[tuple[int, str]] = set()
    try:
        yield process, seen
    finally:
        seen |= tree(process.pid)
        if process.poll() is None:
            process.kill()
        process.wait()
        for pid, _ in {found for found in seen if running(found)}:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        for stream in (process.stdout, process.stderr):
            if stream is not None:
                stream.close()
