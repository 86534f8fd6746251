"""Controllers: a shared cascade (allocation, command filter) and one module per law."""

from .bsc import BSCGains
from .dobsc import DOBSCGains
from .gains import Gains
from .ibs import IBSGains
from .lqr import LQRGains
from .openloop import OpenLoopInput
from .pd import PDGains, PDHoverGains
from .pid import PIDGains
from .registry import CONTROLLERS, ControllerSpec, controller_spec, controllers
from .se3 import SE3Gains
from .smc import SMCGains

__all__ = [
    "BSCGains",
    "CONTROLLERS",
    "ControllerSpec",
    "DOBSCGains",
    "Gains",
    "IBSGains",
    "LQRGains",
    "OpenLoopInput",
    "PDGains",
    "PDHoverGains",
    "PIDGains",
    "SE3Gains",
    "SMCGains",
    "controller_spec",
    "controllers",
]
