"""Rows kept in memory until a session's next save writes them out as one chunk of a log."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class PendingRows:
    """Rows (dicts of arrays, the same names in each) waiting for the next save. `take` hands
    them over as one array a name; `give_back` returns them if their save failed, so that each
    row is written once whatever fails when."""

    pending: list[dict[str, Any]] = field(default_factory=list)

    def take(self) -> dict[str, np.ndarray] | None:
        """The pending rows as arrays (one row each), or None if there are none; they are no
        longer pending after this (`give_back` returns them if their save failed)."""
        if not self.pending:
            return None
        taken = {name: np.stack([entry[name] for entry in self.pending]) for name in self.pending[0]}
        self.pending = []
        return taken

    def give_back(self, rows: dict[str, np.ndarray] | None) -> None:
        """Put rows taken for a save that failed back in front of the pending ones."""
        if rows is None:
            return
        names = list(rows)
        unstacked = [{name: rows[name][i] for name in names} for i in range(len(rows[names[0]]))]
        self.pending = unstacked + self.pending


__all__ = ["PendingRows"]
