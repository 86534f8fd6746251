"""Vehicle parameters: a frozen dataclass with units, presets and the flat kernel array.

The compiled kernels take parameters as a flat ``float64`` array; the ``P_*``
constants below name its slots. Derived coefficients of the paper model
(docs/model.md §1: a1..a5, b1..b3) are computed once in :meth:`QuadParams.to_array`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from .errors import InvalidParameterError, quote

__all__ = ["QuadParams", "PRESETS", "preset"]

# Slots of the flat parameter array (kernel side).
P_M = 0
P_IXX = 1
P_IYY = 2
P_IZZ = 3
P_L = 4
P_KF = 5
P_KM = 6
P_JR = 7
P_WMIN = 8
P_WMAX = 9
P_TAUM = 10
P_KT = 11
P_KR = 12
P_TILT = 13
P_G = 14
P_A1 = 15
P_A2 = 16
P_A3 = 17
P_A4 = 18
P_A5 = 19
P_B1 = 20
P_B2 = 21
P_B3 = 22
# reciprocals: divisions cost ~15 cycles each in the RK4 stages, multiplications ~1
P_INV_M = 23
P_INV_IXX = 24
P_INV_IYY = 25
P_INV_IZZ = 26
P_INV_KF = 27
P_INV_KM = 28
P_INV_TAUM = 29
P_INV_B1 = 30
P_INV_B2 = 31
P_INV_B3 = 32
# tan, cos and sin of the tilt limit: the cone allocations need them every control step
P_TAN_TILT = 33
P_COS_TILT = 34
P_SIN_TILT = 35
NP = 36


@dataclass(frozen=True)
class QuadParams:
    """Physical parameters of a quadrotor (SI units).

    Attributes
    ----------
    m : float
        Mass [kg].
    Ixx, Iyy, Izz : float
        Principal moments of inertia about the body axes [kg·m²].
    l : float
        Arm length, centre to rotor axis [m].
    kf : float
        Thrust coefficient, thrust = kf Ω² [N·s²].
    km : float
        Drag-torque coefficient, torque = km Ω² [N·m·s²].
    jr : float
        Rotor (plus motor bell) inertia about its spin axis [kg·m²].
    omega_min, omega_max : float
        Rotor speed limits [rad/s] (physical actuators only).
    tau_m : float
        First-order motor time constant [s] (full model only; 0 means instantaneous).
    kt : float
        Linear translational drag coefficient [N·s/m].
    kr : float
        Linear rotational drag coefficient [N·m·s].
    max_tilt : float
        Largest roll or pitch the allocation may command [rad].
    g : float
        Gravitational acceleration [m/s²] (0 allowed, for torque-free studies).
    """

    m: float
    Ixx: float
    Iyy: float
    Izz: float
    l: float
    kf: float
    km: float
    jr: float
    omega_min: float
    omega_max: float
    tau_m: float
    kt: float = 0.0
    kr: float = 0.0
    max_tilt: float = math.radians(40.0)
    g: float = 9.81

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            # NumPy integers and floats count as real numbers, bools and strings do not
            if isinstance(value, bool | np.bool_) or not isinstance(
                    value, int | float | np.integer | np.floating):
                raise InvalidParameterError(
                    f"QuadParams.{f.name} must be a real number, got {quote(value)}"
                )
            try:
                number = float(value)
            except OverflowError:  # an integer beyond the float range
                number = math.inf
            if not math.isfinite(number):
                raise InvalidParameterError(
                    f"QuadParams.{f.name} must be finite, got {quote(value)}")
            object.__setattr__(self, f.name, number)
        for name in ("m", "Ixx", "Iyy", "Izz", "l", "kf", "km"):
            if getattr(self, name) <= 0.0:
                raise InvalidParameterError(
                    f"QuadParams.{name} must be > 0, got {getattr(self, name)!r}"
                )
        for name in ("jr", "omega_min", "tau_m", "kt", "kr", "g"):
            if getattr(self, name) < 0.0:
                raise InvalidParameterError(
                    f"QuadParams.{name} must be >= 0, got {getattr(self, name)!r}"
                )
        if self.omega_max <= self.omega_min:
            raise InvalidParameterError(
                f"QuadParams.omega_max ({self.omega_max!r}) must be > "
                f"QuadParams.omega_min ({self.omega_min!r})"
            )
        if not 0.0 < self.max_tilt < math.pi / 2:
            raise InvalidParameterError(
                f"QuadParams.max_tilt must be in (0, pi/2) rad, got {self.max_tilt!r}"
            )
        # the kernels use reciprocals and squares: refuse values whose derived ones overflow
        for name in ("m", "Ixx", "Iyy", "Izz", "l", "kf", "km", "tau_m"):
            v = getattr(self, name)
            if v > 0.0 and not math.isfinite(1.0 / v):
                raise InvalidParameterError(
                    f"QuadParams.{name} = {v!r} is too small (1/{name} overflows)")
        with np.errstate(over="ignore", invalid="ignore"):
            derived = self.to_array()
        if not np.all(np.isfinite(derived)) or not math.isfinite(
                4.0 * self.kf * self.omega_max * self.omega_max):
            bad = next((f.name for f in fields(self) if abs(getattr(self, f.name)) > 1e100),
                       "omega_max")
            raise InvalidParameterError(
                f"QuadParams.{bad} = {getattr(self, bad)!r} is too large (derived "
                "coefficients overflow)")

    # -- presets -------------------------------------------------------------
    @classmethod
    def paper(cls) -> QuadParams:
        """Return the paper's vehicle (UPenn nanoplus class, docs/model.md §3), drag off."""
        return cls(
            m=0.2, Ixx=2.5e-4, Iyy=2.32e-4, Izz=3.738e-4, l=0.086, kf=3.0e-7, km=7.4e-9,
            jr=3.0e-6, omega_min=0.0, omega_max=2020.0, tau_m=0.02,
        )

    @classmethod
    def crazyflie(cls) -> QuadParams:
        """Return a Bitcraze Crazyflie 2.x (docs/model.md §3); jr and tau_m are class estimates."""
        return cls(
            m=0.027, Ixx=1.395e-5, Iyy=1.436e-5, Izz=2.173e-5, l=0.0397, kf=2.88e-8,
            km=7.24e-10, jr=1.0e-8, omega_min=0.0, omega_max=2273.0, tau_m=0.015,
        )

    @classmethod
    def os4(cls) -> QuadParams:
        """Return Bouabdallah's OS4 (docs/model.md §3); omega_max and tau_m are class estimates."""
        return cls(
            m=0.65, Ixx=7.5e-3, Iyy=7.5e-3, Izz=1.3e-2, l=0.23, kf=3.13e-5, km=7.5e-7,
            jr=6.0e-5, omega_min=0.0, omega_max=400.0, tau_m=0.02,
        )

    def with_physical_drag(self) -> QuadParams:
        """Return a copy with the physical-setting drag of docs/model.md §3 (kt 0.01, kr 1e-5)."""
        return replace(self, kt=0.01, kr=1.0e-5)

    # -- derived ---------------------------------------------------------------
    @property
    def hover_omega(self) -> float:
        """Rotor speed that holds the vehicle in hover [rad/s]."""
        return math.sqrt(self.m * self.g / (4.0 * self.kf))

    @property
    def thrust_max(self) -> float:
        """Largest total thrust, all rotors at omega_max [N]."""
        return 4.0 * self.kf * self.omega_max**2

    def to_array(self) -> np.ndarray:
        """Return the flat kernel array (shape ``(NP,)``, slots ``P_*``)."""
        a = np.zeros(NP)
        a[P_M], a[P_IXX], a[P_IYY], a[P_IZZ] = self.m, self.Ixx, self.Iyy, self.Izz
        a[P_L], a[P_KF], a[P_KM], a[P_JR] = self.l, self.kf, self.km, self.jr
        a[P_WMIN], a[P_WMAX], a[P_TAUM] = self.omega_min, self.omega_max, self.tau_m
        a[P_KT], a[P_KR], a[P_TILT], a[P_G] = self.kt, self.kr, self.max_tilt, self.g
        a[P_A1] = (self.Iyy - self.Izz) / self.Ixx
        a[P_A2] = self.jr / self.Ixx
        a[P_A3] = (self.Izz - self.Ixx) / self.Iyy
        a[P_A4] = self.jr / self.Iyy
        a[P_A5] = (self.Ixx - self.Iyy) / self.Izz
        a[P_B1] = self.l / self.Ixx
        a[P_B2] = self.l / self.Iyy
        a[P_B3] = 1.0 / self.Izz
        a[P_INV_M] = 1.0 / self.m
        a[P_INV_IXX] = 1.0 / self.Ixx
        a[P_INV_IYY] = 1.0 / self.Iyy
        a[P_INV_IZZ] = 1.0 / self.Izz
        a[P_INV_KF] = 1.0 / self.kf
        a[P_INV_KM] = 1.0 / self.km
        a[P_INV_TAUM] = 1.0 / self.tau_m if self.tau_m > 0.0 else 0.0
        a[P_INV_B1] = self.Ixx / self.l
        a[P_INV_B2] = self.Iyy / self.l
        a[P_INV_B3] = self.Izz
        a[P_TAN_TILT] = math.tan(self.max_tilt)
        a[P_COS_TILT] = math.cos(self.max_tilt)
        a[P_SIN_TILT] = math.sin(self.max_tilt)
        return a

    @classmethod
    def from_array(cls, a: np.ndarray) -> QuadParams:
        """Rebuild parameters from a kernel array made by :meth:`to_array`."""
        return cls(
            m=a[P_M], Ixx=a[P_IXX], Iyy=a[P_IYY], Izz=a[P_IZZ], l=a[P_L], kf=a[P_KF],
            km=a[P_KM], jr=a[P_JR], omega_min=a[P_WMIN], omega_max=a[P_WMAX],
            tau_m=a[P_TAUM], kt=a[P_KT], kr=a[P_KR], max_tilt=a[P_TILT], g=a[P_G],
        )


PRESETS = {"paper": QuadParams.paper, "crazyflie": QuadParams.crazyflie, "os4": QuadParams.os4}


def preset(name: str) -> QuadParams:
    """Return the preset called ``name`` (one of :data:`PRESETS`)."""
    from .errors import UnknownNameError

    try:
        return PRESETS[name]()
    except KeyError:
        raise UnknownNameError("preset", name, sorted(PRESETS)) from None
