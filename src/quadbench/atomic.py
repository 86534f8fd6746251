"""Atomic writes of files and output folders: build aside, then rename into place.

A reader (or a rerun after a crash or ``kill -9``) sees either the old file, the complete
new one, or nothing, never half a file: ``os.replace`` is atomic on one file system.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text", "check_replaceable", "publish_dir",
           "staging_dir"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# mkstemp/mkdtemp create private (0600/0700) entries; published outputs get the usual modes
_FILE_MODE = 0o666 & ~_umask()
_DIR_MODE = 0o777 & ~_umask()


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (the folder must exist)."""
    p = Path(path)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, p)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def staging_dir(out: str | Path) -> Path:
    """Create and return an empty sibling folder to build ``out`` in (see :func:`publish_dir`).

    Leftovers of earlier runs that were killed (``.NAME.partial-*``) are removed first: they
    were never published, so nothing refers to them.
    """
    p = Path(out)
    p.parent.mkdir(parents=True, exist_ok=True)
    for old in p.parent.glob(f".{p.name}.partial-*"):
        shutil.rmtree(old, ignore_errors=True)
    staged = Path(tempfile.mkdtemp(dir=p.parent, prefix=f".{p.name}.partial-"))
    os.chmod(staged, _DIR_MODE)
    return staged


def publish_dir(staged: str | Path, out: str | Path) -> None:
    """Move the finished folder ``staged`` to ``out``, replacing an existing ``out``.

    Each step is a rename, so ``out`` is at every moment absent, the old complete folder
    or the new complete one.
    """
    src, dst = Path(staged), Path(out)
    old = None
    if dst.exists():
        old = Path(tempfile.mkdtemp(dir=dst.parent, prefix=f".{dst.name}.old-"))
        os.rmdir(old)
        os.replace(dst, old)
    os.replace(src, dst)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def check_replaceable(out: str | Path, force: bool, markers: tuple[str, ...]) -> None:
    """Refuse to overwrite an existing, non-empty ``out`` unless ``force``.

    Even with ``force`` only a folder that holds one of ``markers`` (a previous output of
    the same command) is replaced, so a mistyped ``--out`` cannot delete unrelated files.
    """
    from .errors import InvalidParameterError

    p = Path(out)
    if not p.exists():
        return
    if not p.is_dir():
        raise InvalidParameterError(f"--out {str(p)!r} exists and is not a folder")
    if not any(p.iterdir()):
        return
    if not force:
        raise InvalidParameterError(f"--out {str(p)!r} exists and is not empty; use --force "
                                    "to replace it")
    if not any((p / m).exists() for m in markers):
        raise InvalidParameterError(f"--out {str(p)!r} does not look like a previous output "
                                    f"(no {' or '.join(markers)}); refusing to replace it")
