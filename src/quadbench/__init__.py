"""quadbench: quadrotor simulation and controller benchmarking under disturbances.

Quick start::

    import quadbench as qb
    res = qb.simulate("pd", "paper-nominal")
    print(res.status, res.metrics["rmse_pos"])

The names below load on first use (PEP 562): ``import quadbench`` itself is light, so the
command line starts, and handles Ctrl-C, before NumPy and Numba are imported.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
from typing import TYPE_CHECKING, Any

from .errors import InvalidParameterError, QuadbenchError, UnknownNameError


class _NumbaCacheFirst:
    """Install quadbench's Numba cache locator before the first compiled module is loaded.

    Numba picks a function's cache locator when ``njit(cache=True)`` decorates it, so
    :mod:`quadbench._jit.numbacache` must be imported before any module with kernels; it
    imports Numba, which the light package import above avoids. This import-system hook
    imports it on the first import of any quadbench module that is not known to be light.
    """

    _LIGHT = frozenset(f"{__name__}.{m}" for m in (
        "__main__", "_jit", "_jit.numbacache", "cli", "cli.main", "errors"))

    def __init__(self) -> None:
        self.done = False

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> Any:
        if not self.done and fullname.startswith(__name__ + ".") \
                and fullname not in self._LIGHT:
            # another thread's import of it in progress: this waits on its module lock
            importlib.import_module("._jit.numbacache", __name__)
            self.done = True
        moved = _MOVED.get(fullname.removeprefix(__name__ + "."))
        if moved is not None and fullname.startswith(__name__ + "."):
            return importlib.util.spec_from_loader(fullname, _Alias(f"{__name__}.{moved}"))
        return None  # the usual finders load the module itself


_MOVED = {
    # documented import paths of modules that now live in a layer's folder: the old name
    # is the same module object (docs/architecture.md)
    "simulate": "sim", "stepper": "sim.stepper", "resources": "store.resources",
    "config": "files.config", "gainsfile": "files.gainsfile", "export": "store.export",
    "outdir": "files.outdir", "provenance": "files.provenance", "plugins": "control.plugins",
    "_kmath": "_jit.kmath",
}


class _Alias(importlib.abc.Loader):
    """Load an old module path as the module that now lives at ``target``."""

    def __init__(self, target: str) -> None:
        self.target = target
        self.spec: Any = None

    def create_module(self, spec: Any) -> types.ModuleType:
        module = importlib.import_module(self.target)
        self.spec = module.__spec__
        return module

    def exec_module(self, module: types.ModuleType) -> None:
        # already executed under its own name; the import system has just set the alias's
        # spec on it: the module keeps its own (its real name, file and loader)
        module.__spec__ = self.spec


if not any(isinstance(f, _NumbaCacheFirst) for f in sys.meta_path):
    sys.meta_path.insert(0, _NumbaCacheFirst())

if TYPE_CHECKING:
    __version__: str

    from .control import controller_spec, controllers
    from .control.registry import register_controller
    from .dynamics import full_dynamics, mix, paper_dynamics, unmix
    from .experiments.dataset import load_sweep
    from .params import QuadParams
    from .results import ExitStatus, SimResult
    from .scenarios import Scenario, scenario, scenarios
    from .sim import simulate

_LAZY = {
    "ExitStatus": ".results", "SimResult": ".results", "QuadParams": ".params",
    "Scenario": ".scenarios", "scenario": ".scenarios", "scenarios": ".scenarios",
    "controller_spec": ".control", "controllers": ".control",
    "register_controller": ".control.registry", "full_dynamics": ".dynamics",
    "mix": ".dynamics", "paper_dynamics": ".dynamics", "unmix": ".dynamics",
    "simulate": ".sim", "load_sweep": ".experiments.dataset",
}

__all__ = [
    "ExitStatus",
    "InvalidParameterError",
    "QuadParams",
    "QuadbenchError",
    "Scenario",
    "SimResult",
    "UnknownNameError",
    "__version__",
    "controller_spec",
    "controllers",
    "full_dynamics",
    "load_sweep",
    "mix",
    "paper_dynamics",
    "register_controller",
    "scenario",
    "scenarios",
    "simulate",
    "unmix",
]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("quadbench")
    except PackageNotFoundError:  # pragma: no cover - source tree without install
        return "0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        value: Any = _version()
        globals()[name] = value
        return value
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'quadbench' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | {"__version__"})


_SHADOWED = frozenset({"simulate", "scenarios"})


class _Package(types.ModuleType):
    """The package module: ``quadbench.simulate`` stays the function, not the submodule.

    Importing a submodule binds it as an attribute of the package; for the two names that
    are both a submodule and a public function (``simulate``, ``scenarios``) the function
    wins, as it did when the package imported everything eagerly.
    """

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _SHADOWED and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
