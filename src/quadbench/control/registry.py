"""Registry of controllers: name → kernel id, gains dataclass and description."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import UnknownNameError
from ..params import QuadParams
from .bsc import BSCGains
from .dispatch import (
    C_BSC,
    C_BSC_PAPER,
    C_DOBSC,
    C_IBS,
    C_LQR,
    C_OPEN_LOOP,
    C_PD,
    C_PD_HOVER,
    C_PID,
    C_SE3,
    C_SMC,
)
from .dobsc import DOBSCGains
from .gains import Gains
from .ibs import IBSGains
from .lqr import LQRGains, lqr_prepare
from .openloop import OpenLoopInput
from .pd import PDGains, PDHoverGains
from .pid import PIDGains
from .se3 import SE3Gains
from .smc import SMCGains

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
_register(ControllerSpec("pid", C_PID, PIDGains,
                         "PID cascade with clamping anti-windup and feedforward", True))
_register(ControllerSpec("bsc", C_BSC, BSCGains,
                         "backstepping with feedforward and model cancellation "
                         "(docs/model.md §5)", True))
_register(ControllerSpec("bsc-paper", C_BSC_PAPER, BSCGains,
                         "the paper's backstepping, signs corrected, no feedforward (Saibi et al.)",
                         False))
_register(ControllerSpec("smc", C_SMC, SMCGains,
                         "sliding mode, sign/sat/tanh switching (the paper's SMC)", True))
_register(ControllerSpec("ibs", C_IBS, IBSGains,
                         "integral backstepping (Bouabdallah & Siegwart 2007)", True))
_register(ControllerSpec("dobsc", C_DOBSC, DOBSCGains,
                         "backstepping + linear extended state observer per channel", True))
_register(ControllerSpec("se3", C_SE3, SE3Gains,
                         "geometric tracking on SE(3) (Lee, Leok & McClamroch 2010)", True))
_register(ControllerSpec("lqr", C_LQR, LQRGains,
                         "hover-linearised LQR with flatness feedforward", True,
                         prepare=lqr_prepare))


def controller_spec(name: str) -> ControllerSpec:
    """Return the spec of controller ``name``."""
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise UnknownNameError("controller", name, controllers()) from None


def controllers() -> list[str]:
    """Return the names of the public controllers, in registry order."""
    return [n for n, s in CONTROLLERS.items() if s.public]
