"""Where a rerun recording goes, as given on the command line (pure Python: no rerun import)."""

from __future__ import annotations

import ipaddress
import socket
import os
from dataclasses import dataclass
from pathlib import Path

from dcoach.errors import ConfigError

RERUN_TARGETS = ("save:PATH.rrd", "spawn", "serve")
LOOPBACK = "127.0.0.1"
"""Where a served viewer listens unless the user asks for another address."""


@dataclass(frozen=True)
class RerunTarget:
    """A recording's sink: a file, a local viewer, or a web viewer served from this machine."""

    kind: str
    """'save', 'spawn' or 'serve'."""
    path: Path | None = None
    """The .rrd file, for 'save'."""
    bind: str = LOOPBACK
    """For 'serve': the IP address the viewer's servers listen on."""


def check_bind_address(address: str) -> None:
    """Raise ConfigError unless `address` is an IP address of this machine or a wildcard (0.0.0.0, ::)."""
    try:
        ip = ipaddress.ip_address(address)
    except ValueError:
        raise ConfigError(f"--rerun-bind must be an IP address such as {LOOPBACK} (this machine only) or 0.0.0.0 "
                          f"(every network interface), got {address!r}") from None
    try:
        with socket.socket(socket.AF_INET6 if ip.version == 6 else socket.AF_INET, socket.SOCK_STREAM) as probe:
            probe.bind((address, 0))  # bound, not listening: nothing can connect to it
    except OSError as error:
        raise ConfigError(f"--rerun-bind {address} is not an address of this machine ({error.strerror}); allowed: "
                          f"one of its addresses ({LOOPBACK} or ::1: this machine only), or 0.0.0.0 or :: "
                          "(every network interface)") from None


def parse_rerun_target(text: str, bind: str = LOOPBACK) -> RerunTarget:
    """'save:PATH.rrd' | 'spawn' | 'serve' -> a RerunTarget; anything else, or a `bind` that is
    not an address of this machine (nor a wildcard), raises ConfigError."""
    check_bind_address(bind)
    if text in ("spawn", "serve"):
        return RerunTarget(kind=text, bind=bind)
    if text.startswith("save:") and len(text) > len("save:"):
        path = Path(text[len("save:"):])
        if path.suffix != ".rrd":
            raise ConfigError(f"--rerun save: needs a file ending in .rrd, got {path}")
        check_writable(path)
        return RerunTarget(kind="save", path=path)
    raise ConfigError(f"unknown --rerun target {text!r}; allowed: {', '.join(RERUN_TARGETS)}")


def check_writable(path: Path) -> None:
    """Raise ConfigError unless `path` can be written as a file in a folder that exists already:
    a recording creates no folders, and a file that cannot be written is refused before the
    session starts rather than when rerun first writes to it."""
    folder = path.parent
    if path.is_dir():
        raise ConfigError(f"--rerun save:{path} is a folder; give a file name such as save:{path / 'session.rrd'}")
    if not folder.is_dir():
        raise ConfigError(f"--rerun save:{path}: the folder {folder} does not exist; create it first or save "
                          "into an existing folder")
    existed = path.exists()
    try:
        # Opening is the only test that holds for every file system (/proc, read-only mounts, and
        # root, whom os.access grants everything); append mode leaves an existing file as it is.
        with open(path, "ab"):
            pass
    except OSError as error:
        raise ConfigError(f"--rerun save:{path} cannot be written ({error.strerror or error}); "
                          "save into a folder you can write to") from None
    if not existed:
        os.unlink(path)
