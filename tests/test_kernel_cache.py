"""Numba's cache of quadbench's own functions lives in a folder named after the source."""

from pathlib import Path

import quadbench  # noqa: F401  (installs the cache locator)
from quadbench._jit import numbacache as _numbacache
from quadbench.control.allocation import allocate
from quadbench.control.pd import pd_compute


def test_package_functions_cache_under_the_source_hash():
    # a caller that inlines a callee from another file must not outlive an edit of that
    # file: both cache under a folder named after the hash of the whole package source
    root = _numbacache.cache_root() / "numba" / _numbacache.source_hash()
    for fn in (allocate, pd_compute):
        path = Path(fn._cache._cache_path)
        assert path.is_relative_to(root), path
    assert not list(Path(_numbacache.__file__).parent.rglob("*.nbi"))


def test_source_hash_changes_with_any_file(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    (pkg / "control").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "control" / "b.py").write_text("y = 1\n")
    monkeypatch.setattr(_numbacache, "_PKG", pkg)
    _numbacache.source_hash.cache_clear()
    try:
        h0 = _numbacache.source_hash()
        _numbacache.source_hash.cache_clear()
        (pkg / "control" / "b.py").write_text("y = 2\n")
        assert _numbacache.source_hash() != h0
    finally:
        _numbacache.source_hash.cache_clear()
