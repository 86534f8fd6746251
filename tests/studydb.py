"""Reading an Optuna study's SQLite file from a test while a tune process writes it."""

import sqlite3
from pathlib import Path


def count_trials(db: Path, state: str) -> int:
    """Return how many trials of ``db`` are in ``state``; -1 while it cannot be read.

    Read-only: a plain connect would create an empty ``study.db`` in the output folder
    before the tune process does, which it then rightly refuses as a file it did not write.
    A short timeout: a poll that finds the file busy tries again rather than waiting.
    """
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=0.1) as con:
            return con.execute("SELECT COUNT(*) FROM trials WHERE state = ?",
                               (state,)).fetchone()[0]
    except sqlite3.OperationalError:  # not created yet, or busy
        return -1
