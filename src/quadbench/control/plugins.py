"""Finding plugin controllers: files, the ``QUADBENCH_PLUGINS`` variable, entry points.

A plugin is Python code that calls :func:`quadbench.register_controller` (see the docs page
"Write your own controller"). quadbench loads it from

- a file given with ``--plugin FILE.py`` (any command, repeatable) or listed in the
  environment variable ``QUADBENCH_PLUGINS`` (paths separated by ``:``);
- an installed package that declares an entry point in the group
  ``quadbench.controllers``: its value is a module (imported) or a callable (called), which
  registers the package's controllers.

Every problem is reported as one :class:`PluginError` naming the file or entry point; a
plugin that calls ``sys.exit`` while it is imported is one too (Ctrl-C still interrupts).
What a plugin prints while it is imported goes to stderr: stdout carries quadbench's output
only (``--json``; :func:`stdout_to_stderr`).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ..errors import first_line, quote
from .registry import PluginError, registered, unregister

__all__ = ["ENTRY_POINT_GROUP", "discover", "load_plugin_file", "load_plugins",
           "loaded_plugin_files", "stdout_to_stderr"]

ENTRY_POINT_GROUP = "quadbench.controllers"
ENV_VAR = "QUADBENCH_PLUGINS"

_LOADED: dict[str, str] = {}  # resolved file path -> module name
_DISCOVERED = False

_REDIRECT = threading.Lock()
_redirected: list[Any] = []  # while redirected: [depth, saved fd 1 or None, saved sys.stdout]


def _flush_c_stdout() -> None:
    # compiled code (Numba's print) writes through the C library's stdout buffer: empty it
    # into the file descriptor it was written for before that descriptor is switched
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # no C library to reach (not POSIX)
        pass


@contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Send everything written to stdout to stderr while the block runs.

    Both levels: ``sys.stdout`` (Python's ``print``) and file descriptor 1 (the C library's
    stdout, which compiled Numba code prints to), restored afterwards, so a ``--json``
    command's stdout carries its JSON only and a plugin's text is still seen, on stderr.
    Nested and concurrent blocks (threads) share one redirection, undone when the last
    ends.
    """
    with _REDIRECT:
        if _redirected:
            _redirected[0] += 1
        else:
            saved_fd = None
            try:
                sys.stdout.flush()
            except (AttributeError, OSError, ValueError):  # no stdout, or a closed one
                pass
            _flush_c_stdout()
            try:
                saved_fd = os.dup(1)
                os.dup2(2, 1)
            except OSError:  # descriptor 1 or 2 closed: Python's level only
                if saved_fd is not None:
                    os.close(saved_fd)
                    saved_fd = None
            _redirected[:] = [1, saved_fd, sys.stdout]
            sys.stdout = sys.stderr
    try:
        yield
    finally:
        with _REDIRECT:
            _redirected[0] -= 1
            if _redirected[0] == 0:
                _, saved_fd, saved_stdout = _redirected
                _redirected.clear()
                try:
                    sys.stdout.flush()
                except (AttributeError, OSError, ValueError):
                    pass
                _flush_c_stdout()
                if saved_fd is not None:
                    os.dup2(saved_fd, 1)
                    os.close(saved_fd)
                sys.stdout = saved_stdout


def _exit_text(exc: SystemExit) -> str:
    return "sys.exit()" if exc.code is None else f"sys.exit({quote(exc.code, 80)})"


def _import_guarded(where: str, run: Callable[[], None], undo: Callable[[], None],
                    verb: str) -> None:
    """Run a plugin's import (``run``); turn what it raises into one :class:`PluginError`.

    ``undo`` forgets what it registered before the error propagates (Ctrl-C included);
    ``verb`` (``"imported"`` or ``"loaded"``) says what was being done, in the message.
    """
    _ORIGIN.append(where)
    try:
        with stdout_to_stderr():
            run()
    except PluginError:
        undo()
        raise
    except SyntaxError as exc:
        undo()
        raise PluginError(f"plugin {where}: line {exc.lineno}: {exc.msg}") from None
    except SystemExit as exc:  # the plugin's exit is not quadbench's
        undo()
        raise PluginError(f"plugin {where}: called {_exit_text(exc)} while being {verb}"
                          ) from None
    except Exception as exc:
        undo()
        doing = {"imported": "importing", "loaded": "loading"}.get(verb, verb)
        raise PluginError(f"plugin {where}: {doing} it raised {type(exc).__name__}: "
                          f"{first_line(exc)}") from None
    except BaseException:  # Ctrl-C: interrupts, and leaves no half-loaded plugin behind
        undo()
        raise
    finally:
        _ORIGIN.pop()


def load_plugin_file(path: str | os.PathLike[str]) -> list[str]:
    """Import a plugin file once; return the names of the controllers it registered."""
    p = Path(path).expanduser()
    try:
        real = p.resolve(strict=True)
    except (OSError, RuntimeError):
        raise PluginError(f"plugin {quote(str(path))}: no such file") from None
    if not real.is_file():
        raise PluginError(f"plugin {quote(str(path))}: not a regular file")
    if real.suffix != ".py":
        raise PluginError(f"plugin {quote(str(real))}: must be a Python file (.py)")
    key = str(real)
    if key in _LOADED and registered(origin=key):
        return registered(origin=key)  # (a file whose controllers were removed loads again)
    digest = hashlib.sha256(key.encode()).hexdigest()[:10]
    modname = f"quadbench_plugin_{real.stem}_{digest}"
    spec = importlib.util.spec_from_file_location(modname, real)
    if spec is None or spec.loader is None:
        raise PluginError(f"plugin {key}: cannot be imported")
    module = importlib.util.module_from_spec(spec)
    before = set(registered())
    sys.modules[modname] = module

    def undo() -> None:
        _forget(before)
        sys.modules.pop(modname, None)

    loader = spec.loader
    _import_guarded(key, lambda: loader.exec_module(module), undo, "imported")
    added = [n for n in registered() if n not in before]
    if not added:
        del sys.modules[modname]
        raise PluginError(f"plugin {key}: registers no controller (call "
                          "quadbench.register_controller(...) in it)")
    _LOADED[key] = modname
    return added


def _forget(before: set[str]) -> None:
    unregister(n for n in registered() if n not in before)


_ORIGIN: list[str] = []


def current_origin() -> str | None:
    """Return the plugin file being loaded, if any (registrations take it as origin)."""
    return _ORIGIN[-1] if _ORIGIN else None


def load_plugins(files: tuple[str, ...] | list[str]) -> list[str]:
    """Load several plugin files; return every controller name they registered."""
    names: list[str] = []
    for f in files:
        names.extend(load_plugin_file(f))
    return names


def loaded_plugin_files() -> tuple[str, ...]:
    """Return the plugin files loaded in this process (for worker processes)."""
    # only files whose controllers are still registered: worker processes load these, and
    # a file whose controllers were removed (or that is gone) is not part of the work
    return tuple(k for k in _LOADED if registered(origin=k))


def discover() -> None:
    """Load the plugins of ``QUADBENCH_PLUGINS`` and of installed packages, once."""
    global _DISCOVERED
    if _DISCOVERED:
        return
    _DISCOVERED = True
    env = os.environ.get(ENV_VAR, "")
    for item in env.split(":"):
        if item.strip():
            load_plugin_file(item.strip())
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINT_GROUP):
        before = set(registered())

        def load(ep: Any = ep) -> None:
            obj = ep.load()
            if callable(obj):
                obj()

        def undo(before: set[str] = before) -> None:
            _forget(before)

        _import_guarded(f"entry point {ep.name} = {ep.value}", load, undo, "loaded")
