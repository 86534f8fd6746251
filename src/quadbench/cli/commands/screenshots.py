"""``quadbench screenshots``: a report's pages in headless Chromium."""

from __future__ import annotations

import argparse

__all__ = ["command"]


def command(ns: argparse.Namespace) -> int:
    """Take the screenshots the flags ask for; return the exit status."""
    from pathlib import Path

    from ...report.screenshots import take_screenshots

    for path in take_screenshots(Path(ns.report), Path(ns.out)):
        print(f"wrote {path} ({path.stat().st_size // 1024} KiB)")
    return 0
