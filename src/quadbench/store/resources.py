"""Memory and disk estimates, checked before anything large is allocated or written.

A run's memory is dominated by its time tables (the reference rows at every step, the
disturbance rows at every half step) and its log; a sweep's by the chunk in flight and by
the rows its summary reads back. :func:`require_memory` compares an itemised estimate
with the memory this machine can give (``MemAvailable`` in ``/proc/meminfo``, or the
physical memory from ``os.sysconf`` where that file does not exist) and refuses, in one
line, work that cannot fit, saying how to shrink it. The estimates are deliberately
simple (bytes of the arrays, times a factor for the temporaries that build them) and err
on the large side.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterable, Mapping
from pathlib import Path

from ..errors import ResourceError

__all__ = ["BUILD_FACTOR", "FLOAT", "available_memory", "disk_free", "fmt_bytes",
           "physical_memory", "require_disk", "require_memory", "run_memory", "table_bytes"]

FLOAT = 8
"""Bytes of one float64."""

BUILD_FACTOR = 2.0
"""Peak/final ratio while a time table is sampled (its rows plus same-sized temporaries)."""


def fmt_bytes(n: float) -> str:
    """Return ``n`` bytes in a readable unit (``"1.5 GiB"``)."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1e} PiB"  # pragma: no cover - unreachable


def physical_memory() -> int:
    """Return this machine's physical memory [bytes] (0 when unknown)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 0


def available_memory() -> int:
    """Return the memory available to a new allocation [bytes].

    ``MemAvailable`` from ``/proc/meminfo`` (Linux); elsewhere the physical memory.
    """
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return physical_memory()


def table_bytes(rows: int, width: int, itemsize: int = FLOAT) -> int:
    """Bytes of a ``rows × width`` array."""
    return int(rows) * int(width) * int(itemsize)


def run_memory(tables: Mapping[str, int], log_rows: int = 0, log_width: int = 0
               ) -> dict[str, int]:
    """Itemised peak memory of one run [bytes].

    Parameters
    ----------
    tables : mapping
        ``{name: bytes}`` of the time tables the run actually allocates (e.g. reference
        and disturbance rows); each counts :data:`BUILD_FACTOR` times for its temporaries.
    log_rows, log_width : int
        Logged rows and float64 columns per row (all logged signals together).
    """
    out = {name: int(BUILD_FACTOR * b) for name, b in tables.items() if b}
    if log_rows > 0:
        out["log"] = table_bytes(log_rows, log_width)
    return out


def require_memory(what: str, items: Mapping[str, int] | Iterable[tuple[str, int]],
                   shrink: str, limit: int | None = None) -> int:
    """Refuse (:class:`ResourceError`) work whose estimate exceeds the available memory.

    Parameters
    ----------
    what : str
        What needs the memory, e.g. ``"this run"``.
    items : mapping or iterable of (name, bytes)
        The estimate, itemised.
    shrink : str
        How to make it smaller (shown in the message).
    limit : int or None
        Bytes allowed (default :func:`available_memory`).

    Returns
    -------
    int
        The total estimate [bytes].
    """
    parts = dict(items)
    total = sum(parts.values())
    avail = available_memory() if limit is None else int(limit)
    if avail > 0 and total > avail:
        big = sorted(parts.items(), key=lambda kv: -kv[1])[:3]
        detail = ", ".join(f"{k} {fmt_bytes(v)}" for k, v in big)
        phys = physical_memory()
        machine = (f"this machine has {fmt_bytes(phys)} ({fmt_bytes(avail)} available)"
                   if phys else f"{fmt_bytes(avail)} is available")
        raise ResourceError(f"{what} needs about {fmt_bytes(total)} of memory ({detail}) but "
                            f"{machine}; {shrink}")
    return total


def disk_free(path: str | Path) -> int:
    """Free bytes on the file system holding ``path`` (or its nearest existing parent)."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return int(shutil.disk_usage(p).free)
    except OSError:
        return 0


def require_disk(what: str, nbytes: int, path: str | Path, shrink: str) -> None:
    """Refuse (:class:`ResourceError`) output of ``nbytes`` that cannot fit at ``path``."""
    free = disk_free(path)
    if free > 0 and nbytes > free:
        raise ResourceError(f"{what} needs at least {fmt_bytes(nbytes)} of disk but "
                            f"{str(path)!r} has {fmt_bytes(free)} free; {shrink}")
