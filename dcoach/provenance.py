"""Which code made a result: the commit of the working tree the testbed runs from."""

from __future__ import annotations

import subprocess
from pathlib import Path


def code_version() -> str:
    """The commit the testbed runs (with '+changes' for a dirty tree), or the package's version
    where it is not run from a git working tree."""
    root = Path(__file__).resolve().parents[1]
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return commit + ("+changes" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        from importlib.metadata import PackageNotFoundError, version
        try:
            return "dcoach-arm-testbed " + version("dcoach-arm-testbed")
        except PackageNotFoundError:
            return "unknown"
