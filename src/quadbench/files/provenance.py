"""Provenance of a result: which quadbench, which commit, which machine, which command.

Every file quadbench publishes as a result (the paper report and its ``metrics.json``, a
sweep's ``_sweep.json`` and ``_summary.html``, a gains file written by ``tune``) records
:func:`provenance`, so a number can be traced to the code and the environment that made
it.
"""

from __future__ import annotations

import datetime
import platform
import shlex
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = ["git_commit", "provenance"]


def git_commit(path: str | Path | None = None) -> str | None:
    """Return the git commit of the checkout holding ``path`` (default: this package).

    A trailing ``+dirty`` marks uncommitted changes to tracked files. Returns None when git
    is missing, ``path`` is not inside a work tree (an installed wheel), or git fails or
    takes more than a few seconds: provenance never stops a run.
    """
    where = Path(path) if path is not None else Path(__file__).resolve().parent
    if not where.is_dir():
        where = where.parent

    def git(*args: str) -> str | None:
        try:
            proc = subprocess.run(["git", "-C", str(where), *args], capture_output=True,
                                  text=True, timeout=5, check=False)
        except (OSError, subprocess.SubprocessError):
            return None
        return proc.stdout.strip() if proc.returncode == 0 else None

    commit = git("rev-parse", "HEAD")
    if not commit:
        return None
    # only a checkout whose tree contains this package describes this code
    top = git("rev-parse", "--show-toplevel")
    if top is None or not Path(__file__).resolve().is_relative_to(Path(top).resolve()):
        return None
    status = git("status", "--porcelain", "--untracked-files=no")
    return commit + ("+dirty" if status else "")


def provenance(argv: Sequence[str] | None = None) -> dict[str, str | None]:
    """Return the provenance record of a result.

    Parameters
    ----------
    argv : sequence of str or None
        The command line to record (default ``sys.argv``).

    Returns
    -------
    dict
        ``quadbench`` (version), ``git_commit`` (None outside a checkout), ``date``
        (UTC, ISO 8601), ``python``, ``numpy``, ``numba``, ``platform`` and ``command``
        (the command line, shell-quoted).
    """
    import numba
    import numpy

    from .. import __version__

    args = list(sys.argv if argv is None else argv)
    if args:
        name = Path(args[0]).name or args[0]
        # ``python -m quadbench`` runs quadbench/__main__.py: the same command
        args[0] = "quadbench" if name == "__main__.py" else name
    return {
        "quadbench": __version__,
        "git_commit": git_commit(),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "platform": platform.platform(),
        "command": shlex.join(args),
    }
