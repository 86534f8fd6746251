"""Registry of controllers: name → kernel id, gains dataclass and description."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import UnknownNameError
from ..params import QuadParams
from .dispatch import C_OPEN_LOOP, C_PD, C_PD_HOVER
from .gains import Gains
from .openloop import OpenLoopInput
from .pd import PDGains, PDHoverGains

__all__ = ["CONTROLLERS", "ControllerSpec", "controller_spec", "controllers"]


def _plain(gains: Gains, model: QuadParams) -> np.ndarray:
    return gains.to_array()


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller.

    Attributes
    ----------
    name : str
        Registry name (CLI ``-c``).
    cid : int
        Kernel id in :func:`quadbench.control.dispatch.control_step`.
    gains_type : type
        Its gains dataclass; ``gains_type()`` gives the defaults.
    summary : str
        One line: the law and its source.
    feedforward : bool
        Whether it feeds the reference's derivatives forward.
    prepare : callable
        ``(gains, model params) -> kernel gains array`` (e.g. LQR solves its Riccati
        equation here, once per run).
    public : bool
        Listed by :func:`controllers` (test-only inputs are not).
    """

    name: str
    cid: int
    gains_type: type[Gains]
    summary: str
    feedforward: bool
    prepare: Callable[[Gains, QuadParams], np.ndarray] = _plain
    public: bool = True

    def default_gains(self) -> Gains:
        """Return the default gains."""
        return self.gains_type()


CONTROLLERS: dict[str, ControllerSpec] = {}


def _register(spec: ControllerSpec) -> None:
    CONTROLLERS[spec.name] = spec


_register(ControllerSpec("open-loop", C_OPEN_LOOP, OpenLoopInput,
                         "constant U, for model tests", False, public=False))
_register(ControllerSpec("pd", C_PD, PDGains,
                         "PD cascade, no cancellation or feedforward (the paper's PDC)", False))
_register(ControllerSpec("pd-hover", C_PD_HOVER, PDHoverGains,
                         "near-hover linear PD, small-angle allocation (minimal baseline)", False))


def controller_spec(name: str) -> ControllerSpec:
    """Return the spec of controller ``name``."""
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise UnknownNameError("controller", name, controllers()) from None


def controllers() -> list[str]:
    """Return the names of the public controllers, in registry order."""
    return [n for n, s in CONTROLLERS.items() if s.public]
