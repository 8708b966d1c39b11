"""Writing files off the control loop: one write at a time on a worker thread."""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable


class BackgroundWriter:
    """Runs `write()` calls one at a time on a worker thread, so that a save (about 0.1 s of
    file writes at a full buffer) does not hold up a paced control step. `submit` waits for the
    previous write first; `wait` waits for the last one. A failed write is handed to its
    `on_error`, or reported on stderr without one."""

    def __init__(self) -> None:
        self._thread: threading.Thread | None = None

    def submit(self, write: Callable[[], None], on_error: Callable[[Exception], None] | None = None) -> None:
        self.wait()

        def run() -> None:
            try:
                write()
            except Exception as error:  # a thread's exception would otherwise vanish
                if on_error is not None:
                    on_error(error)
                else:
                    print(f"\nsaving failed: {error}", file=sys.stderr)

        self._thread = threading.Thread(target=run, name="session-save")
        self._thread.start()

    def wait(self) -> None:
        if self._thread is not None:
            self._thread.join()
            self._thread = None
