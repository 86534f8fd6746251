"""Drawing the report's static figures in worker processes.

Drawing (text layout, rasterising, PDF font embedding) is the slow part of a report, and
it is plain single-threaded Python: worker processes draw figures in parallel. A
:class:`FigureJobs` forks its workers when it is created, so they see the results as they
are at that moment: ``quadbench paper`` starts the paper figures as soon as the runs they
show are done and draws them while the rest of the reproduction is simulated.

A worker never outlives its parent: on Linux it asks the kernel for ``SIGKILL`` when the
parent dies (``prctl(PR_SET_PDEATHSIG)``; the "parent" is the thread that forked it, so
create a :class:`FigureJobs` in a thread that lives as long as it), elsewhere a daemon
thread checks ``os.getppid()`` twice a second; a worker whose parent is already gone when
it starts exits at once. Forked workers also close their copy of a held output folder's
lock (:mod:`quadbench.files.outdir`), so a ``kill -9`` of the parent frees the folder.
"""

from __future__ import annotations

import ctypes
import io
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import nullcontext
from pathlib import Path
from typing import Any

from ..store.atomic import atomic_write_bytes
from .pdffonts import lean_pdf_fonts

__all__ = ["EMBED_DPI", "FigureJobs", "can_fork", "embedded_png", "write_figures"]

Spec = tuple[str, str, Any]
"""``(file stem, caption, figure or function that draws it)``."""

_WORK: tuple[Sequence[Spec], tuple[str, ...], Path] | None = None
"""A worker's figures, formats and folder (set by the initializer; never pickled)."""


EMBED_DPI = 110
"""Resolution of a figure the page shows as an image [dots per inch]: 788 px across the
7.16 in width, about the widest it is drawn (611 px in two columns, 724 px in one), where
the files in ``figures/`` have 200."""


def embedded_png(fig: Any, dpi: int = EMBED_DPI) -> bytes:
    """Return ``fig`` as a small PNG for the page: ``dpi``, at most 256 colours, optimised.

    A figure of lines and text has few colours; an octree palette keeps each controller's
    colour (a median cut merges the thin lines into the grey of the panes).
    """
    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    img = Image.open(io.BytesIO(buf.getvalue())).convert("RGB")
    out = io.BytesIO()
    img.quantize(colors=256, method=Image.Quantize.FASTOCTREE,
                 dither=Image.Dither.NONE).save(out, format="PNG", optimize=True)
    return out.getvalue()


def _save(stem: str, fig: Any, formats: tuple[str, ...], figdir: Path) -> bytes | None:
    """Write ``fig`` in every format; return a small PNG of it when the page shows it."""
    import matplotlib.pyplot as plt

    from .figures import EMBEDDED

    for ext in formats:
        buf = io.BytesIO()
        with lean_pdf_fonts() if ext == "pdf" else nullcontext():
            fig.savefig(buf, format=ext)
        atomic_write_bytes(figdir / f"{stem}.{ext}", buf.getvalue())
    png = embedded_png(fig) if stem.startswith(EMBEDDED) else None
    plt.close(fig)
    return png


_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


def _die_with_parent(parent: int) -> None:
    """End this worker when the process ``parent`` dies (see the module docstring)."""
    armed = False
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
    if os.getppid() != parent:  # it died before the signal was asked for
        os._exit(1)
    if not armed:
        def watch() -> None:
            while os.getppid() == parent:
                time.sleep(0.5)
            os._exit(1)

        threading.Thread(target=watch, name="quadbench-parent-watch", daemon=True).start()


def _init(figures: Sequence[Spec], formats: tuple[str, ...], figdir: Path,
          parent: int | None = None) -> None:
    global _WORK
    if parent is not None:
        _die_with_parent(parent)
    _WORK = (figures, formats, figdir)
    # Ctrl-C reaches the whole process group: the parent handles it and shuts the workers
    # down, so a worker waiting for its next figure prints no traceback
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _draw(i: int) -> bytes | None:
    """Draw and write figure ``i`` of this worker's figures."""
    from .figures import publication_style

    assert _WORK is not None  # set by _init in every worker
    figures, formats, figdir = _WORK
    stem, _caption, make = figures[i]
    with publication_style():
        return _save(stem, make(), formats, figdir)


def can_fork() -> bool:
    """Whether figures can be drawn by forked workers here (POSIX; not Windows)."""
    return "fork" in mp.get_all_start_methods()


class FigureJobs:
    """Figures being drawn by ``jobs`` forked worker processes (see the module docstring).

    Parameters
    ----------
    figures : sequence
        ``(stem, caption, make)``: ``make()`` returns a matplotlib figure.
    formats : tuple of str
        Formats to write (``png``, ``svg``, ``pdf``).
    figdir : Path
        Folder the files go to (it must exist).
    jobs : int
        Worker processes.
    """

    def __init__(self, figures: Sequence[Spec], formats: tuple[str, ...], figdir: Path,
                 jobs: int) -> None:
        self.stems = [stem for stem, _cap, _make in figures]
        self._pool = ProcessPoolExecutor(max(1, min(jobs, len(figures))),
                                         mp_context=mp.get_context("fork"), initializer=_init,
                                         initargs=(list(figures), formats, figdir,
                                                   os.getpid()))
        self._futures: list[Future[bytes | None]] = [self._pool.submit(_draw, i)
                                                     for i in range(len(figures))]

    def take_back(self) -> list[str]:
        """Withdraw the figures not started yet; return their stems (to draw elsewhere)."""
        back = [stem for stem, f in zip(self.stems, self._futures, strict=True) if f.cancel()]
        self.stems = [s for s in self.stems if s not in back]
        self._futures = [f for f in self._futures if not f.cancelled()]
        return back

    def results(self) -> dict[str, bytes | None]:
        """Wait for every figure; return the embedded PNGs by stem (None: not embedded)."""
        return {stem: f.result() for stem, f in zip(self.stems, self._futures, strict=True)}

    def close(self, kill: bool = False) -> None:
        """Stop: figures not started are dropped, the workers end.

        ``kill``: on an interrupt, the workers are killed rather than waited for (a figure
        takes up to a few seconds to draw; its half-written file is in the scratch folder,
        which is removed).
        """
        for f in self._futures:
            f.cancel()
        if kill:
            # the executor has no public way to stop a running task: its worker processes
            # (a private attribute, present since Python 3.2) are killed instead
            for proc in list(getattr(self._pool, "_processes", {}).values()):
                proc.kill()
        self._pool.shutdown(wait=True, cancel_futures=True)


def write_figures(figures: Sequence[Spec], formats: tuple[str, ...], figdir: Path, jobs: int,
                  started: FigureJobs | None = None) -> list[bytes | None]:
    """Write every static figure; return the embedded PNGs, in the order of ``figures``.

    Figures of ``started`` that its workers have begun are waited for; the others are
    drawn by ``jobs`` new worker processes when they are not drawn yet (functions) and the
    platform can fork, else here (the new workers see the results as they are now).
    """
    from .figures import publication_style

    done: dict[str, bytes | None] = {}
    if started is not None:
        started.take_back()
    rest = [f for f in figures if started is None or f[0] not in started.stems]
    lazy = bool(rest) and all(callable(f[2]) for f in rest)
    if lazy and jobs > 1 and can_fork():
        more = FigureJobs(rest, formats, figdir, jobs)
        try:
            done.update(more.results())
        except BaseException:
            more.close(kill=True)  # an interrupt: stop now, not after the figures
            raise
        more.close()
    else:
        with publication_style():
            for stem, _cap, make in rest:
                done[stem] = _save(stem, make() if lazy else make, formats, figdir)
    if started is not None:
        done.update(started.results())
    return [done[stem] for stem, _cap, _make in figures]

