"""quadbench: quadrotor simulation and controller benchmarking under disturbances.

Quick start::

    import quadbench as qb
    res = qb.simulate("pd", "paper-nominal")
    print(res.status, res.metrics["rmse_pos"])
"""

from importlib.metadata import PackageNotFoundError, version

# first: where Numba caches the kernels, before any is compiled (see the module)
from . import _numbacache  # noqa: F401, I001

# ruff: isort: split

from .control import controller_spec, controllers
from .control.registry import register_controller
from .dynamics import full_dynamics, mix, paper_dynamics, unmix
from .errors import InvalidParameterError, QuadbenchError, UnknownNameError
from .params import QuadParams
from .results import ExitStatus, SimResult
from .scenarios import Scenario, scenario, scenarios
from .simulate import simulate

try:
    __version__ = version("quadbench")
except PackageNotFoundError:  # pragma: no cover - source tree without install
    __version__ = "0+unknown"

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
    "mix",
    "paper_dynamics",
    "register_controller",
    "scenario",
    "scenarios",
    "simulate",
    "unmix",
]
