"""The folders the testbed writes into: what kind of folder one is (from the files that mark it),
and whether files can be written there at all (checked before any work starts)."""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from dcoach.errors import FolderError

MIN_FREE_BYTES = 1 << 20
"""Less free space than this [bytes] on a folder's file system counts as full (a session's state
alone is several MB)."""

FOLDER_KINDS: tuple[tuple[str, str], ...] = (
    ("sweep.json", "a sweep (python -m tasks.sweep --out)"),
    ("session.json", "a teaching session (--session)"),
    ("evaluation.json", "an evaluation (python -m tasks.evaluate --out)"),
    ("curves.csv", "an evaluation (python -m tasks.evaluate --out)"),
    ("meta/info.json", "a LeRobot dataset (python -m tasks.export --out)"),
)
"""(marker file, what a folder holding it is), the first marker present deciding."""


def folder_kind(directory: str | os.PathLike) -> str | None:
    """What `directory` holds, by its marker file (FOLDER_KINDS), or None (missing, empty, or
    plain files such as a teaching command's --out)."""
    directory = Path(directory)
    for marker, kind in FOLDER_KINDS:
        if (directory / marker).is_file():
            return kind
    return None


def refuse_kind(directory: str | os.PathLike, expected: str, option: str, *allowed: str) -> None:
    """Raise FolderError if `directory` holds a folder of a kind other than `allowed` (markers of
    FOLDER_KINDS): `option` (the command's option naming it, or '') expects `expected`."""
    directory = Path(directory)
    for marker, kind in FOLDER_KINDS:
        if marker not in allowed and (directory / marker).is_file():
            raise FolderError(f"{option + ' ' if option else ''}{directory}: that folder holds {kind}, not "
                              f"{expected}; give another folder")


def check_writable(directory: str | os.PathLike, option: str, remedy: str = "give a folder you can write in") -> None:
    """Raise FolderError, naming `option` and ending in `remedy`, if files cannot be written in
    `directory` (or, where it does not exist yet, in the nearest folder above it that does): a path
    that is a file, a read-only file system, no write permission, or a full disk. Nothing is created
    or left behind."""
    directory = Path(os.path.abspath(directory))
    existing = directory
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise FolderError(f"{option} {directory}: {existing} is a file, not a folder")
    where = "" if existing == directory else f" (it would be made in {existing})"
    status = os.statvfs(existing)
    if status.f_flag & os.ST_RDONLY:
        raise FolderError(f"{option} {directory}: {existing} is on a read-only file system{where}; {remedy}")
    free = status.f_bavail * status.f_frsize
    if free < MIN_FREE_BYTES:
        raise FolderError(f"{option} {directory}: its file system is full ({free / 1e6:.1f} MB free){where}; "
                          f"free some space, or {remedy}")
    try:  # permissions, quotas, ACLs, dropped capabilities: only a real write tells
        handle, probe = tempfile.mkstemp(prefix=".write-check-", dir=existing)
    except OSError as error:
        reason = ("it is not writable by this user" if error.errno in (errno.EACCES, errno.EPERM)
                  else error.strerror or str(error))
        raise FolderError(f"{option} {directory}: {existing}: {reason}{where}; {remedy}") from None
    os.close(handle)
    os.unlink(probe)


__all__ = ["FOLDER_KINDS", "MIN_FREE_BYTES", "check_writable", "folder_kind", "refuse_kind"]
