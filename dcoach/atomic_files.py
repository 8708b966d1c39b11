"""Files replaced atomically: a crash in the middle of a write leaves the previous file intact."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import IO


def write_atomically(path: str | os.PathLike, write: Callable[[IO], None], binary: bool = False) -> Path:
    """Call `write(stream)` on a temporary file beside `path`, flush it to disk, then rename it
    over `path` (a rename within a folder is atomic on POSIX). A write that fails removes its
    temporary file (on a full disk it would hold the space the next save needs) and re-raises."""
    path = Path(path)
    temporary = path.with_name(path.name + ".tmp")
    try:
        with open(temporary, "wb" if binary else "w", **({} if binary else {"newline": ""})) as stream:
            write(stream)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException as error:
        if isinstance(error, OSError) and error.filename is None:  # a failed write names no file: say which
            error.filename = str(path)
        try:
            temporary.unlink(missing_ok=True)
        except OSError:  # e.g. a folder in the way, or the place went read-only: the first error is the one to see
            pass
        raise
    directory = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(directory)  # the rename itself survives a power cut
    finally:
        os.close(directory)
    return path
