"""A servo chain on a pseudo-terminal: a client opens `port_path` as it would a USB adapter's
port; a thread answers its instruction packets with the chain's status packets."""

from __future__ import annotations

import os
import select
import termios
import threading
import time
import tty
from collections.abc import Callable

from dcoach.arm.dynamixel.protocol import StreamDecoder
from dcoach.arm.dynamixel.servo_chain import ServoChain

SPEEDS = {getattr(termios, name): int(name[1:]) for name in dir(termios)
          if name.startswith("B") and name[1:].isdigit()}
"""termios speed constant -> bits per second."""


class PtyBus:
    """The chain's side of a pty. `lock` guards the chain against the plant that moves it;
    `before_packet`, if given, is called (under the lock) before each packet is handled."""

    def __init__(self, chain: ServoChain, lock: threading.Lock, before_packet: Callable[[], None] | None = None):
        self.chain = chain
        self.lock = lock
        self.before_packet = before_packet
        self.master, slave = os.openpty()
        tty.setraw(slave)
        self.port_path = os.ttyname(slave)
        self._slave = slave  # kept open so the pty stays up between clients
        self._stop = threading.Event()
        self.hung_up = False
        self._thread: threading.Thread | None = None
        # Wakes the thread's select at once to end it, so that the pty's descriptors are closed only
        # after the thread is done with them: a number closed under a waiting select can be handed to
        # the next file the process opens, whose bytes the thread would then read.
        self._wake_read, self._wake_write = os.pipe()

    def line_baud(self) -> int | None:
        """The speed the client set its port to [bit/s] (None: not a standard one)."""
        try:
            return SPEEDS.get(termios.tcgetattr(self._slave)[5])
        except (termios.error, OSError):
            return None

    def _loop(self) -> None:
        """Reads packets and sends replies when due. A late reply does not hold up the packets
        after it (a client that gave up on it has sent another): replies wait in `pending`, and
        those to one packet go out in order, each `delay` after the one before."""
        decoder = StreamDecoder()
        pending: list[tuple[float, bytes]] = []  # (when [monotonic s], bytes), in sending order
        while not self._stop.is_set() and not self.hung_up:
            wait = 0.05 if not pending else max(0.0, pending[0][0] - time.monotonic())
            ready, _, _ = select.select([self.master, self._wake_read], [], [], wait)
            if self._wake_read in ready:
                return
            while pending and pending[0][0] <= time.monotonic():
                _, data = pending.pop(0)
                if not self.hung_up:
                    os.write(self.master, data)
            if not ready:
                continue
            try:
                data = os.read(self.master, 4096)
            except OSError:
                continue
            baud = self.line_baud()
            for packet in decoder.feed(data):
                with self.lock:
                    if self.before_packet is not None:
                        self.before_packet()
                    replies = self.chain.handle(packet, baud)
                due = time.monotonic()
                for reply in replies:
                    due += reply.delay
                    pending.append((due, reply.data))
                pending.sort(key=lambda item: item[0])

    def start(self) -> None:
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _end_thread(self) -> None:
        """Wake the thread and wait for it to end (unless this is that thread)."""
        os.write(self._wake_write, b"x")
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)

    def hang_up(self) -> None:
        """The port goes away, as an unplugged USB adapter would: the client's reads fail."""
        if self.hung_up:
            return
        self.hung_up = True
        self._end_thread()
        os.close(self._slave)
        os.close(self.master)

    def stop(self) -> None:
        """End the thread and close the pty (and hang up, if it has not)."""
        self._stop.set()
        self.hang_up()
        if self._wake_read >= 0:
            os.close(self._wake_read)
            os.close(self._wake_write)
            self._wake_read = self._wake_write = -1
