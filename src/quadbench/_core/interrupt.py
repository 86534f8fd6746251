"""Compiled work that a Ctrl-C (or SIGTERM) stops within a control period.

A compiled loop holds the main thread until it returns, and Python runs signal handlers
only between bytecodes of the main thread: a run of minutes would ignore Ctrl-C for
minutes. :func:`run_interruptibly` therefore runs the compiled parts in worker threads
(the engine releases the GIL) while the main thread waits, where the interrupt arrives at
once. It then calls ``stop`` (for the engine: :func:`quadbench._core.engine.halt`, which
ends every run at its next control instant), waits for the parts to stop and re-raises the
interrupt. A part that does not stop within :data:`GRACE` (a controller law stuck in an
endless loop never returns to the engine) is left behind in its daemon thread, and the
interrupt is raised all the same: the caller gets control back, and a command line exits.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence

__all__ = ["GRACE", "TimedOut", "run_interruptibly"]

GRACE = 0.5
"""Seconds the parts get to stop after an interrupt [s]."""


class TimedOut(Exception):
    """The parts did not return within the ``timeout`` of :func:`run_interruptibly`."""


def run_interruptibly(parts: Sequence[Callable[[], None]],
                      stop: Callable[[], None] | None = None, *, threads: bool = True,
                      timeout: float | None = None) -> None:
    """Run ``parts`` (each in its own thread) until all return, or until an interrupt.

    Parameters
    ----------
    parts : sequence of callables
        Compiled work that reads ``halt``; each runs in a daemon thread.
    stop : callable or None
        Called when the main thread is interrupted: it makes the parts return soon (the
        engine's at their next control instant).
    threads : bool
        False runs the parts here, one after the other (short work, or a call from a thread
        other than the main one, where no signal arrives): no thread is started.
    timeout : float or None
        Seconds after which waiting stops with :class:`TimedOut` (the parts are left in
        their daemon threads); None: no limit. Only with threads.

    Raises
    ------
    KeyboardInterrupt
        (or whatever the signal handler raised) once the parts stopped or :data:`GRACE`
        passed; the first exception a part raised, after all of them returned.
    """
    if not threads or (timeout is None
                       and threading.current_thread() is not threading.main_thread()):
        for part in parts:
            part()
        return
    errors: list[BaseException] = []
    # each part's own "done" event: Thread.join and is_alive cannot be trusted once a
    # join was interrupted (Python 3.11 then reports a running thread as stopped)
    done = [threading.Event() for _ in parts]

    def guarded(part: Callable[[], None], finished: threading.Event) -> Callable[[], None]:
        def run() -> None:
            try:
                part()
            except BaseException as exc:  # handed to the main thread
                errors.append(exc)
            finally:
                finished.set()
        return run

    workers = [threading.Thread(target=guarded(p, d), name="quadbench-engine", daemon=True)
               for p, d in zip(parts, done, strict=True)]
    end = None if timeout is None else time.monotonic() + timeout
    try:
        for w in workers:
            w.start()
        for d in done:
            # the wait returns to run a signal handler, which raises here
            while not d.wait(0.5):
                if end is not None and time.monotonic() > end:
                    raise TimedOut
    except BaseException:
        if stop is not None:
            stop()
        deadline = time.monotonic() + GRACE
        for d in done:
            d.wait(max(deadline - time.monotonic(), 0.0))
        raise
    if errors:
        raise errors[0]
