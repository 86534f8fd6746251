"""``quadbench sweep``: a grid into a dataset (:func:`quadbench.workflows.write_sweep`)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ...errors import QuadbenchError, quote

__all__ = ["command"]

FILE_FLAGS = {"controllers": "--controllers", "scenarios": "--scenarios", "scales": "--scales",
              "mass_errors": "--mass-errors", "seeds": "--seeds", "duration": "--duration"}
"""The flags that describe a sweep (dest: option): a sweep FILE decides them instead."""

_FLAG_DEFAULTS: dict[str, Any] = {"scenarios": "paper-ramp", "scales": "1", "mass_errors": "0",
                                  "seeds": 1}
"""Their values when not given (a parser that leaves them None gets these)."""


def _given(ns: argparse.Namespace) -> list[str]:
    """Return the sweep-describing flags given on the command line, as options.

    The parser gives them no defaults (None: not given), so ``--seeds 1`` counts as given.
    """
    return [opt for dest, opt in FILE_FLAGS.items() if getattr(ns, dest, None) is not None]


def _flags_doc(ns: argparse.Namespace) -> dict[str, Any]:
    """Return the sweep document that the command-line flags describe."""

    def numbers(flag: str, text: str) -> list[float]:
        try:
            return [float(x) for x in text.split(",")]
        except ValueError:
            raise QuadbenchError(f"{flag} {quote(text)}: expected comma-separated numbers") \
                from None

    def flag(dest: str) -> Any:
        v = getattr(ns, dest, None)
        return _FLAG_DEFAULTS[dest] if v is None else v

    doc: dict[str, Any] = {
        "name": "cli", "controllers": ns.controllers.split(","),
        "scenarios": flag("scenarios").split(","), "seeds": flag("seeds"),
        "grid": {"disturbance_scale": numbers("--scales", flag("scales")),
                 "mass_error": numbers("--mass-errors", flag("mass_errors"))},
    }
    if ns.duration is not None:
        doc["duration"] = ns.duration
    return doc


def command(ns: argparse.Namespace) -> int:
    """Run the sweep a file or the flags describe; return the exit status."""
    import time

    from rich.progress import BarColumn, TextColumn, TimeRemainingColumn

    from ...experiments.sweep import parse_sweep, read_sweep_file
    from ...workflows import write_sweep
    from ..progress import Bars, say

    if (ns.file is None) == (ns.controllers is None):
        raise QuadbenchError("give either a sweep FILE or --controllers (not both)")
    if ns.file is not None:
        given = _given(ns)
        if given:  # silently ignored before: the file decides them
            raise QuadbenchError(f"{given[0]} cannot be combined with a sweep FILE "
                                 f"({quote(ns.file)}): set it in the file")
        spec = read_sweep_file(ns.file)  # validates everything before anything is written
    else:
        spec = parse_sweep(_flags_doc(ns), "command line")
    columns = (TextColumn("sweep"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
               TextColumn("{task.fields[rate]} runs/s"), TimeRemainingColumn())
    t0 = 0.0

    def tick(done: int, total: int) -> None:
        nonlocal t0
        bar, new = bars.get("sweep", total=total, columns=columns)
        if new:  # the runs start: the folder is held
            t0 = time.perf_counter()
            bar.update(description="runs", completed=0, rate="-")
            return
        rate = done / max(time.perf_counter() - t0, 1e-9)
        bar.update(completed=done, rate=f"{rate:.0f}")

    with Bars() as bars:
        report = write_sweep(spec, ns.out, gains=ns.gains, scheduler=ns.scheduler,
                             dask_local=ns.dask_local, force=ns.force, progress=tick, say=say)
    print(f"{report.runs} runs in {report.path} ({report.seconds:.1f} s); summary "
          f"{report.summary}")
    for msg in report.warnings:
        print(f"quadbench sweep: warning: {msg}", file=sys.stderr, flush=True)
    return 0
