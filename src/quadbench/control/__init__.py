"""Controllers: a shared cascade (allocation, command filter) and one module per law."""

from .gains import Gains
from .openloop import OpenLoopInput
from .pd import PDGains
from .registry import CONTROLLERS, ControllerSpec, controller_spec, controllers

__all__ = [
    "CONTROLLERS",
    "ControllerSpec",
    "Gains",
    "OpenLoopInput",
    "PDGains",
    "controller_spec",
    "controllers",
]
