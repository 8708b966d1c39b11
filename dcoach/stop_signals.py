"""Signals that stop a long loop at a step's end rather than the program: Ctrl-C (SIGINT),
SIGTERM and SIGHUP. The session loop and the batch executors both use them."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
"""Ctrl-C, what a job scheduler or `kill` sends, and a closed terminal: each stops a session with
its state kept."""


@contextlib.contextmanager
def on_stop_signals(react: Callable[[str], None]) -> Iterator[None]:
    """Within the block, SIGINT, SIGTERM and SIGHUP call react('SIGINT', ...) instead of their
    usual handlers (which are restored after it); on the main thread only."""
    previous = {number: signal.getsignal(number) for number in STOP_SIGNALS}
    for number in STOP_SIGNALS:
        signal.signal(number, lambda signum, frame: react(signal.Signals(signum).name))
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


@contextlib.contextmanager
def stop_on_signals() -> Iterator[dict[str, str]]:
    """Within the block, Ctrl-C (SIGINT), SIGTERM and SIGHUP set the yielded dict's 'signal' entry instead
    of ending the program, so that a loop can stop at the end of a step with its state whole.
    Elsewhere than on the main thread, a no-op."""
    caught: dict[str, str] = {}
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return
    with on_stop_signals(lambda name: caught.setdefault("signal", name)):
        yield caught


__all__ = ["STOP_SIGNALS", "on_stop_signals", "stop_on_signals"]
