"""A command run in the test's own process, for the tests of what it says and how it exits: no new
interpreter importing torch and MuJoCo for each. A test that is about the process itself (signals,
a parent's death, a fresh interpreter's imports) starts a real one instead."""

from __future__ import annotations

import importlib
import subprocess
from collections.abc import Callable, Sequence

import pytest


def run_here(capsys: pytest.CaptureFixture, command: str, args: Sequence[str],
             main: Callable[[list[str]], None] | None = None) -> subprocess.CompletedProcess:
    """`python -m COMMAND ARGS` (e.g. 'tasks.sweep') run in this process by its main(argv) (or
    `main`): its exit status, standard output and standard error, as subprocess.run gives them."""
    main = main or importlib.import_module(command).main
    capsys.readouterr()  # what the test printed before is not the command's
    status = 0
    try:
        main(list(args))
    except SystemExit as stop:
        status = stop.code
    captured = capsys.readouterr()
    return subprocess.CompletedProcess(["python", "-m", command, *args], status, captured.out, captured.err)


def refuse_viewer_servers(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make starting a rerun viewer server fail the test: a command run here that took a bad
    --rerun option by mistake would otherwise serve its recording until a signal came."""
    import dcoach.viz.recorder

    def no_server(bind: str):
        raise AssertionError(f"a rerun viewer server was started on {bind}")
    monkeypatch.setattr(dcoach.viz.recorder, "ViewerServer", no_server)
