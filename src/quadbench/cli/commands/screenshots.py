"""``quadbench screenshots``: a report's pages in headless Chromium."""

from __future__ import annotations

import argparse
import os

__all__ = ["command"]


def command(ns: argparse.Namespace) -> int:
    """Take the screenshots the flags ask for; return the exit status."""
    from pathlib import Path

    from ...errors import OutputError, quote
    from ...files.outdir import preflight
    from ...report.screenshots import take_screenshots

    out = preflight(ns.out)  # like every --out: refused in one line before any work
    try:
        written = take_screenshots(Path(ns.report), out)
    except OSError as exc:
        # the folder cannot be made or written (a pseudo file system such as /proc lets
        # the checks pass and fails the mkdir): the user's --out, not the machine
        where = os.path.abspath(exc.filename) if isinstance(exc.filename, str) else ""
        if where and (where == str(out) or where.startswith(str(out).rstrip(os.sep) + os.sep)):
            raise OutputError(f"--out {quote(ns.out)} cannot be created or written: "
                              f"{exc.strerror or exc}") from None
        raise
    for path in written:
        print(f"wrote {path} ({path.stat().st_size // 1024} KiB)")
    return 0
