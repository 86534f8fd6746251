"""Where Numba caches the package's own compiled functions, and why not next to the source.

Numba's cache (``cache=True``) checks only the source file of the function it compiled.
Most kernel functions here inline others from other modules (``forceinline``), so editing
``allocation.py`` would leave ``pd.py``'s cached machine code, with the old allocation
inlined, in use: compiled and plain-Python runs then disagree, silently. This module gives
Numba a cache locator for quadbench's own files that puts their cache in a folder named
after a hash of the whole package source (and the Numba and Python versions): any edit,
upgrade or reinstall starts a fresh folder. It also keeps the install folder read-only
(no ``__pycache__/*.nbi`` written into site-packages).

Importing it installs the locator; :mod:`quadbench` imports it first, before any
``njit(cache=True)`` runs. It uses Numba's locator interface (``_CacheLocator``)
through its list of locator classes (``CacheImpl._locator_classes``); if a Numba
version lacks it, the default in-tree cache is used.
"""

from __future__ import annotations

import hashlib
import os
import stat
import sys
import tempfile
from functools import cache
from pathlib import Path
from typing import Any

import numba

__all__ = ["cache_root", "install", "source_hash"]

_PKG = Path(__file__).resolve().parent.parent  # the package, one folder up


def _refusal(folder: Path, follow: bool) -> str | None:
    """Why ``folder`` (existing) is not private to this user, or None if it is.

    The cache holds generated Python modules that quadbench imports and machine code it
    runs: a folder another user owns, or can write to, would run their code.
    """
    try:
        st = os.stat(folder) if follow else os.lstat(folder)
    except OSError as exc:
        return f"cannot be checked ({exc.strerror})"
    if not stat.S_ISDIR(st.st_mode):
        return "is not a folder" if follow or not stat.S_ISLNK(st.st_mode) else \
            "is a symbolic link"
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        return f"is owned by another user (uid {st.st_uid})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"is writable by other users (mode {stat.S_IMODE(st.st_mode):o})"
    return None


def _usable(folder: Path, follow: bool) -> str | None:
    """Create ``folder`` private (0700) if missing; return why it cannot be used, or None."""
    try:
        folder.mkdir(mode=0o700, parents=True)
    except FileExistsError:
        pass
    except OSError as exc:
        return f"cannot be created ({exc.strerror})"
    why = _refusal(folder, follow)
    if why is not None:
        return why
    try:
        probe = folder / f".probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        return f"is not writable ({exc.strerror})"
    return None


def cache_root() -> Path:
    """Return the writable, private root of quadbench's caches (created on first use).

    ``QUADBENCH_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/quadbench`` or
    ``~/.cache/quadbench``, else a per-user folder ``quadbench-<uid>`` in the temporary
    directory. A folder quadbench creates is private (mode 0700). An existing one must
    belong to this user and be writable by nobody else: the cache holds generated modules
    that quadbench imports, so another user's folder would run their code.

    A ``QUADBENCH_CACHE_DIR`` that fails this is refused (an error). The default folder
    that fails it (or cannot be written) is skipped for the temporary one, which is used
    only if it is a real folder (not a link) of this user that nobody else can write; if
    that fails too, the error names both folders. The fix either way: make the folder
    yours and private (``chmod go-w``) or set ``QUADBENCH_CACHE_DIR`` to a private folder.

    Raises
    ------
    QuadbenchError
        No usable folder, in one line naming the folders and the fix.
    """
    from ..errors import QuadbenchError, quote

    env = os.environ.get("QUADBENCH_CACHE_DIR")
    if env:
        why = _usable(Path(env), follow=True)
        if why is not None:
            raise QuadbenchError(f"QUADBENCH_CACHE_DIR {quote(env)} {why}: quadbench imports "
                                 "the compiled kernels it caches there; set "
                                 "QUADBENCH_CACHE_DIR to a folder of yours that only you "
                                 "can write")
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    root = (Path(xdg) if xdg else Path.home() / ".cache") / "quadbench"
    tmp = Path(tempfile.gettempdir()) / f"quadbench-{os.getuid()}"
    # the user's own cache folder may be a link (to another disk); the shared temporary
    # directory's may not (anyone could have made it)
    why = _usable(root, follow=True)
    if why is None:
        return root
    why_tmp = _usable(tmp, follow=False)
    if why_tmp is None:
        return tmp
    raise QuadbenchError(f"no usable folder for compiled kernels: {str(root)!r} {why}, and "
                         f"{str(tmp)!r} {why_tmp}; set QUADBENCH_CACHE_DIR to a folder of "
                         "yours that only you can write")


@cache
def source_hash() -> str:
    """Return a short hash of every ``.py`` file of the package and the tool versions."""
    h = hashlib.sha256(f"numba {numba.__version__} python {sys.version}".encode())
    for f in sorted(_PKG.rglob("*.py")):
        rel = f.relative_to(_PKG).as_posix().encode()
        data = f.read_bytes()
        h.update(len(rel).to_bytes(8, "little") + rel + len(data).to_bytes(8, "little") + data)
    return h.hexdigest()[:16]


def install() -> None:
    """Put quadbench's locator first in Numba's list (once; a no-op if unsupported)."""
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    base = getattr(caching, "_CacheLocator", None)
    mixin = getattr(caching, "_SourceFileBackedLocatorMixin", None)
    if impl is None or base is None or mixin is None:  # pragma: no cover - other Numba
        return
    classes: list[Any] = impl._locator_classes
    if any(getattr(c, "_quadbench", False) for c in classes):
        return

    class _PackageLocator(mixin, base):  # type: ignore[misc, valid-type]
        _quadbench = True

        def __init__(self, py_func: Any, py_file: str) -> None:
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            rel = Path(py_file).resolve().parent.relative_to(_PKG)
            self._cache_path = str(cache_root() / "numba" / source_hash() / rel)

        def get_cache_path(self) -> str:
            return self._cache_path

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            try:
                Path(py_file).resolve().relative_to(_PKG)
            except (ValueError, OSError):
                return None  # not quadbench's own file: Numba's usual locators
            return super().from_function(py_func, py_file)

    classes.insert(0, _PackageLocator)


install()
