"""``quadbench paper``: the reproduction report (:func:`quadbench.workflows.write_paper`)."""

from __future__ import annotations

import argparse

__all__ = ["command"]


def command(ns: argparse.Namespace) -> int:
    """Write the report as the flags describe; return the exit status."""
    from ...workflows import write_paper
    from ..progress import Progress

    with Progress("paper") as bar:
        # write_paper compiles the kernels it needs first (in parallel) and says so
        report = write_paper(ns.out, quick=ns.quick, controllers=ns.controllers,
                             gains=ns.gains, tuned=ns.tuned, note=ns.note, force=ns.force,
                             progress=bar)
    res = report.results
    print(f"wrote {report.path} ({res.seconds:.1f} s of simulation)")
    for c in res.claims:
        print(f"  [{c.verdict}] {c.claim}")
    return 0
