"""Progress of long work, on a terminal and in a pipe.

On a terminal :class:`Progress` shows a rich progress bar that disappears when done. When
stdout is not a terminal (CI, a pipe, a notebook) it prints plain lines on stderr instead:
one when the phase changes (the text before ``:`` in a description) and otherwise at
most one every few seconds, each with the elapsed time, the count and an estimate of the
time left when the total is known. :func:`compile_kernels` compiles the kernels a
command needs before its work starts, saying so when they are not cached yet, and
:func:`preflight_output` checks a command's output file before that work.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType
from typing import Any, TextIO

from ..errors import InvalidParameterError, OutputError, printable, quote

__all__ = ["QUIET_START", "Bars", "Progress", "compile_kernels", "preflight_output", "say",
           "tasks_for"]


def say(msg: str, stream: TextIO | None = None) -> None:
    """Write the one line ``quadbench: MSG`` on stderr (or ``stream``), e.g. a compilation's."""
    out = stream or sys.stderr
    out.write(f"quadbench: {printable(msg)}\n")
    out.flush()


def compile_kernels(tasks: Iterable[Any], stream: TextIO | None = None) -> None:
    """Compile the kernels ``tasks`` (:class:`quadbench._core.kernels.Task`) not cached yet.

    They compile in parallel processes; one line on stderr says so first, with an estimate
    ("compiling simulation kernels, one time, about N s"), and one when done. Nothing is
    printed when every kernel is cached.
    """
    from .._core.kernels import ensure

    ensure(tasks, lambda msg: say(msg, stream))


def tasks_for(controllers: Iterable[str], plants: Iterable[int], lanes: int = 1) -> list[Any]:
    """Return the kernel tasks of runs of ``controllers`` on ``plants`` (engine codes).

    With ``lanes > 1`` (batches) also the lane passes of the controllers that have one
    (:func:`quadbench.sim.compile.kernel_tasks`).
    """
    from ..sim.compile import kernel_tasks

    return kernel_tasks(controllers, plants, lanes)


def preflight_output(path: str | Path, flag: str, force: bool, suffixes: Iterable[str]) -> Path:
    """Check before any work that the output file ``path`` can be written; return it.

    :func:`quadbench.files.outdir.preflight_file`'s checks, then two that only the write
    would find otherwise, after the run: the suffix exactly as the writers take it
    (``UP.CSV`` is refused, naming ``.csv``), and a file actually created and removed in
    the folder (a folder that looks writable but is not, such as ``/proc``).

    Raises
    ------
    InvalidParameterError
        For a suffix, name or folder that cannot be used.
    OutputError
        When no file can be created in the folder.
    """
    import tempfile

    from ..files.outdir import preflight_file

    sfx = tuple(suffixes)
    out = preflight_file(path, flag, force, sfx)
    if out.suffix not in sfx:  # preflight_file ignores case; the writers do not
        raise InvalidParameterError(f"{flag} {quote(str(path))}: the suffix must be one of "
                                    f"{', '.join(sfx)} (lowercase), got {quote(out.suffix)}")
    try:
        fd, probe = tempfile.mkstemp(dir=out.parent, prefix=".quadbench-probe-")
    except OSError as exc:
        raise OutputError(f"{flag} {quote(str(path))}: cannot create a file in "
                          f"{quote(str(out.parent))}: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(probe)
    return out


QUIET_START = 1.0
"""Seconds of work before the first plain progress line: a command that fails at once
(a user's mistake, Ctrl-C) then prints its one error line and nothing else."""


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
        self._held: list[str] = []  # phase lines of the quiet first second, not yet written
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
            self._task = self._bar.add_task(_plain(self.label), total=self.total)
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._bar is not None:
            self._bar.__exit__(exc_type, exc, tb)
            self._bar = None
        elif exc_type is None and (self.lines or time.monotonic() - self._t0 >= QUIET_START):
            self._flush_held()
            self._write(f"done in {time.monotonic() - self._t0:.0f} s")

    def _flush_held(self) -> None:
        held, self._held = self._held, []
        for text in held:
            self._write(text)

    def _write(self, text: str) -> None:
        out = self.stream or sys.stderr
        out.write(f"quadbench {self.label}: {printable(text)}\n")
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
            # the bar's columns render rich markup: a name in brackets is text, not a style
            kw: dict[str, Any] = {k: _plain(v) if isinstance(v, str) else v
                                  for k, v in fields.items()}
            if description is not None:
                kw["description"] = _plain(description)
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
        if elapsed < QUIET_START:
            # held back: quick work (or a quick failure) prints nothing; longer work gets
            # these lines, one per phase, once the first second has passed
            self._held.append(" ".join(parts))
            return
        self._flush_held()
        self._write(" ".join(parts))

    def __call__(self, description: str) -> None:
        """Report a new step by its description (a ``progress=`` callback)."""
        self.update(description=description)


def _plain(text: str) -> str:
    """Return ``text`` for a rich column: markup escaped, control characters made visible."""
    from rich.markup import escape

    return escape(printable(text))


class Bars:
    """One :class:`Progress` display at a time, each opened when its work starts.

    For work that reports through callbacks (the Python functions behind ``sweep`` and
    ``tune``): :meth:`get` returns the display of a label, opening it (and closing the one
    before, with its "done" line) the first time; leaving the ``with`` block closes the
    last one, with the exception if one is unwinding (then it prints no "done" line).
    """

    def __init__(self) -> None:
        self.current: Progress | None = None

    def __enter__(self) -> Bars:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close(exc_type, exc, tb)

    def get(self, label: str, total: int | None = None, **kwargs: Any) -> tuple[Progress, bool]:
        """Return the display of ``label`` and whether it was opened by this call.

        ``total`` and ``kwargs`` (those of :class:`Progress`) apply when it is opened.
        """
        if self.current is not None and self.current.label == label:
            return self.current, False
        self.close()
        bar = Progress(label, total, **kwargs)
        bar.__enter__()
        self.current = bar
        return bar, True

    def close(self, exc_type: type[BaseException] | None = None,
              exc: BaseException | None = None, tb: TracebackType | None = None) -> None:
        """Close the open display, if any."""
        bar, self.current = self.current, None
        if bar is not None:
            bar.__exit__(exc_type, exc, tb)
