"""Atomic writes of files: written aside, then renamed into place.

A reader (or a rerun after a crash or ``kill -9``) sees either the old file, the complete
new one, or nothing, never half a file: ``os.replace`` is atomic on one file system. A
failed write (a full disk, a read-only folder) removes its temporary file and raises
:class:`~quadbench.errors.OutputError` naming the file, so nothing partial is left.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import OutputError

__all__ = ["atomic_write_bytes", "atomic_write_text", "publish_file"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# mkstemp/mkdtemp create private (0600/0700) entries; published outputs get the usual modes
_FILE_MODE = 0o666 & ~_umask()


def _tmp_prefix(p: Path) -> str:
    # bounded: a long target name must not make the temporary name exceed NAME_MAX
    return f".{p.name[:64]}."


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (the folder must exist)."""
    p = Path(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=_tmp_prefix(p), suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, p)
        tmp = None
    except OSError as exc:
        raise OutputError(f"cannot write {str(p)!r}: {exc.strerror or exc}") from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def publish_file(tmp: str | Path, path: str | Path) -> None:
    """Give the finished temporary file ``tmp`` the usual mode and rename it to ``path``."""
    try:
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
