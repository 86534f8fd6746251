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
import sys
import tempfile
from functools import cache
from pathlib import Path
from typing import Any

import numba

__all__ = ["cache_root", "install", "source_hash"]

_PKG = Path(__file__).resolve().parent.parent  # the package, one folder up


def cache_root() -> Path:
    """Return the writable root of quadbench's caches (created on first use).

    ``QUADBENCH_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/quadbench`` or
    ``~/.cache/quadbench``; a per-user folder in the temporary directory if none of those
    can be written.
    """
    env = os.environ.get("QUADBENCH_CACHE_DIR")
    if env:
        root = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = (Path(xdg) if xdg else Path.home() / ".cache") / "quadbench"
    for folder in (root, Path(tempfile.gettempdir()) / f"quadbench-{os.getuid()}"):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            probe = folder / f".probe-{os.getpid()}"
            probe.write_bytes(b"")
            probe.unlink()
            return folder
        except OSError:
            continue
    from ..errors import QuadbenchError

    raise QuadbenchError(f"no writable folder for compiled kernels (tried {root}); set "
                         "QUADBENCH_CACHE_DIR")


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
