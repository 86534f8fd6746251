"""Finding plugin controllers: files, the ``QUADBENCH_PLUGINS`` variable, entry points.

A plugin is Python code that calls :func:`quadbench.register_controller` (see the docs page
"Write your own controller"). quadbench loads it from

- a file given with ``--plugin FILE.py`` (any command, repeatable) or listed in the
  environment variable ``QUADBENCH_PLUGINS`` (paths separated by ``:``);
- an installed package that declares an entry point in the group
  ``quadbench.controllers``: its value is a module (imported) or a callable (called), which
  registers the package's controllers.

Every problem is reported as one :class:`PluginError` naming the file or entry point.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from pathlib import Path

from .registry import PluginError, registered, unregister

__all__ = ["ENTRY_POINT_GROUP", "discover", "load_plugin_file", "load_plugins",
           "loaded_plugin_files"]

ENTRY_POINT_GROUP = "quadbench.controllers"
ENV_VAR = "QUADBENCH_PLUGINS"

_LOADED: dict[str, str] = {}  # resolved file path -> module name
_DISCOVERED = False


def load_plugin_file(path: str | os.PathLike[str]) -> list[str]:
    """Import a plugin file once; return the names of the controllers it registered."""
    p = Path(path).expanduser()
    try:
        real = p.resolve(strict=True)
    except (OSError, RuntimeError):
        raise PluginError(f"plugin {str(path)[:200]!r}: no such file") from None
    if not real.is_file():
        raise PluginError(f"plugin {str(path)[:200]!r}: not a regular file")
    if real.suffix != ".py":
        raise PluginError(f"plugin {str(real)!r}: must be a Python file (.py)")
    key = str(real)
    if key in _LOADED:
        return registered(origin=key)
    digest = hashlib.sha256(key.encode()).hexdigest()[:10]
    modname = f"quadbench_plugin_{real.stem}_{digest}"
    spec = importlib.util.spec_from_file_location(modname, real)
    if spec is None or spec.loader is None:
        raise PluginError(f"plugin {key}: cannot be imported")
    module = importlib.util.module_from_spec(spec)
    before = set(registered())
    sys.modules[modname] = module
    _ORIGIN.append(key)
    try:
        spec.loader.exec_module(module)
    except PluginError:
        _forget(before)
        del sys.modules[modname]
        raise
    except SyntaxError as exc:
        _forget(before)
        del sys.modules[modname]
        raise PluginError(f"plugin {key}: line {exc.lineno}: {exc.msg}") from None
    except Exception as exc:
        _forget(before)
        del sys.modules[modname]
        raise PluginError(f"plugin {key}: importing it raised {type(exc).__name__}: "
                          f"{str(exc)[:200]}") from None
    finally:
        _ORIGIN.pop()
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
    return tuple(_LOADED)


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
        where = f"entry point {ep.name} = {ep.value}"
        before = set(registered())
        _ORIGIN.append(where)
        try:
            obj = ep.load()
            if callable(obj):
                obj()
        except PluginError:
            _forget(before)
            raise
        except Exception as exc:
            _forget(before)
            raise PluginError(f"plugin {where}: loading it raised {type(exc).__name__}: "
                              f"{str(exc)[:200]}") from None
        finally:
            _ORIGIN.pop()
