"""Progress of long work, on a terminal and in a pipe.

On a terminal :class:`Progress` shows a rich progress bar that disappears when done. When
stdout is not a terminal (CI, a pipe, a notebook) it prints plain lines on stderr instead:
one when the phase changes (the text before ``:`` in a description) and otherwise at
most one every few seconds, each with the elapsed time, the count and an estimate of the
time left when the total is known. :func:`announce_compilation` says, before the work
starts, that the one-time compilation of the simulation kernels is about to happen.
"""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import Any, TextIO

__all__ = ["COMPILE_SECONDS", "Progress", "announce_compilation", "kernels_compiled"]

COMPILE_SECONDS = 75
"""Compilation time of one simulation kernel [s], measured on a loaded 2-core machine."""

_KERNELS = {"simulate": ("_run_paper", "_run_full"), "batch": ("run_batch",)}
"""Compiled engine functions a kind of work needs (names in :mod:`quadbench.engine`)."""


def kernels_compiled(kind: str = "simulate") -> bool | None:
    """Return whether the engine kernels ``kind`` needs are in Numba's disk cache.

    ``kind`` is ``simulate`` (single runs) or ``batch`` (sweeps). None when it cannot be
    told (a Numba without the cache internals this reads).
    """
    from . import engine

    try:
        for name in _KERNELS[kind]:
            disp = getattr(engine, name, None)
            if disp is None or not hasattr(disp, "_cache"):
                continue
            magic = disp.targetctx.codegen().magic_tuple()
            index = disp._cache._cache_file._load_index()
            if not any(key[1] == magic for key in index):
                return False
    except (AttributeError, OSError, TypeError, ValueError, IndexError):
        return None
    return True


def announce_compilation(kind: str = "simulate", stream: TextIO | None = None) -> bool:
    """Print a line on stderr if the kernels ``kind`` needs are not compiled yet.

    Returns whether it printed. The estimate counts :data:`COMPILE_SECONDS` per kernel.
    """
    if kernels_compiled(kind) is not False:
        return False
    n = len(_KERNELS[kind])
    out = stream or sys.stderr
    out.write(f"quadbench: compiling simulation kernels, one time, about {n * COMPILE_SECONDS} s "
              "(cached for every later run)\n")
    out.flush()
    return True


class Progress:
    """A progress display for long work: a bar on a terminal, plain lines in a pipe.

    Parameters
    ----------
    label : str
        What runs, e.g. ``paper`` (the start of every plain line).
    total : int or None
        Number of steps, when known.
    every : float
        Seconds between plain lines within one phase.
    tty : bool or None
        Force terminal (True) or plain (False) mode; default: whether stdout is a terminal.
    stream : file or None
        Where plain lines go (default stderr).
    columns : tuple or None
        Extra rich columns for the terminal bar (``{task.fields[...]}`` from ``update``).
    """

    def __init__(self, label: str, total: int | None = None, *, every: float = 5.0,
                 tty: bool | None = None, stream: TextIO | None = None,
                 columns: tuple[Any, ...] | None = None) -> None:
        self.label = label
        self.total = total
        self.every = every
        self.tty = sys.stdout.isatty() if tty is None else tty
        self.stream = stream
        self._columns = columns
        self._bar: Any = None
        self._task: Any = None
        self._t0 = time.monotonic()
        self._last = -1e9
        self._phase: str | None = None
        self.description = label
        self.completed = 0
        self.lines = 0

    def __enter__(self) -> Progress:
        self._t0 = time.monotonic()
        if self.tty:
            from rich.progress import (
                BarColumn,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )
            from rich.progress import Progress as RichProgress

            cols = self._columns or (
                (TextColumn("{task.description}"), BarColumn(),
                 TextColumn("{task.completed}/{task.total}"), TimeRemainingColumn())
                if self.total else (TextColumn("{task.description}"), TimeElapsedColumn()))
            self._bar = RichProgress(*cols, transient=True)
            self._bar.__enter__()
            self._task = self._bar.add_task(self.label, total=self.total)
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._bar is not None:
            self._bar.__exit__(exc_type, exc, tb)
            self._bar = None
        elif exc_type is None and self.lines:
            self._write(f"done in {time.monotonic() - self._t0:.0f} s")

    def _write(self, text: str) -> None:
        out = self.stream or sys.stderr
        out.write(f"quadbench {self.label}: {text}\n")
        out.flush()
        self.lines += 1

    def update(self, description: str | None = None, completed: int | None = None,
               **fields: Any) -> None:
        """Report progress: a new description and/or the number of steps done."""
        if description is not None:
            self.description = description
        if completed is not None:
            self.completed = completed
        if self._bar is not None:
            kw: dict[str, Any] = dict(fields)
            if description is not None:
                kw["description"] = description
            if completed is not None:
                kw["completed"] = completed
            self._bar.update(self._task, **kw)
            return
        now = time.monotonic()
        phase = self.description.split(":", 1)[0]
        if phase == self._phase and now - self._last < self.every:
            return
        self._phase = phase
        self._last = now
        elapsed = now - self._t0
        parts = [f"[{elapsed:.0f} s]", self.description]
        if self.total:
            parts.append(f"{self.completed}/{self.total}")
            if 0 < self.completed < self.total:
                left = elapsed * (self.total - self.completed) / self.completed
                parts.append(f"about {left:.0f} s left")
        parts += [f"{k} {v}" for k, v in fields.items()]
        self._write(" ".join(parts))

    def __call__(self, description: str) -> None:
        """Report a new step by its description (a ``progress=`` callback)."""
        self.update(description=description)
