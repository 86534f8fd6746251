"""Time-dependent disturbances (SPEC §7), sampled on the half-step grid for the engine.

Each disturbance is a frozen dataclass whose :meth:`sample` returns rows of shape
``(n, NDIST)``: force in the world frame [N], torque in the body frame [N·m] and wind
velocity in the world frame [m/s] (acting through the drag coefficient ``kt``).
Disturbances add up. The run's disturbance scale multiplies force and torque columns.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ._checks import check_fields
from .errors import InvalidParameterError, quote
from .layout import D_F, D_TAU, D_WIND, NDIST

__all__ = [
    "ConstantForce",
    "Disturbance",
    "DrydenWind",
    "Impulse",
    "PaperRamp",
    "Sinusoid",
    "sample_all",
]


@dataclass(frozen=True)
class Disturbance:
    """Base class of time-only disturbances.

    Constructors check every field (finite numbers, three per vector, documented signs)
    and raise :class:`~quadbench.errors.InvalidParameterError` naming the field.
    """

    _nonneg: ClassVar[tuple[str, ...]] = ()
    _positive: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        check_fields(self, nonneg=self._nonneg, positive=self._positive)

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Return disturbance rows at times ``t`` [s], shape ``(len(t), NDIST)``."""
        raise NotImplementedError

    @property
    def onset(self) -> float | None:
        """Time the disturbance starts [s], if it has one."""
        return None


@dataclass(frozen=True)
class PaperRamp(Disturbance):
    """The paper's ramp: F_i = min(rate (t − t0), limit) N for t ≥ t0 on x, y and z.

    Defaults are the paper's 9 N/s from t0 = 10 s saturating at 9 N (SPEC §7).
    """

    rate: float = 9.0
    limit: float = 9.0
    t0: float = 10.0

    _nonneg: ClassVar[tuple[str, ...]] = ("rate", "limit")

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Return the ramp force rows."""
        rows = np.zeros((t.size, NDIST))
        f = np.clip(self.rate * (t - self.t0), 0.0, self.limit)
        rows[:, D_F:D_F + 3] = f[:, None]
        return rows

    @property
    def onset(self) -> float | None:
        """Ramp start [s]."""
        return self.t0


@dataclass(frozen=True)
class ConstantForce(Disturbance):
    """A force [N] (world frame) and torque [N·m] (body frame) switched on at ``t0`` [s]."""

    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque: tuple[float, float, float] = (0.0, 0.0, 0.0)
    t0: float = 0.0

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Return the step rows."""
        rows = np.zeros((t.size, NDIST))
        on = (t >= self.t0)[:, None]
        rows[:, D_F:D_F + 3] = np.where(on, np.asarray(self.force, dtype=float), 0.0)
        rows[:, D_TAU:D_TAU + 3] = np.where(on, np.asarray(self.torque, dtype=float), 0.0)
        return rows

    @property
    def onset(self) -> float | None:
        """Switch-on time [s]."""
        return self.t0


def sample_all(dists: Sequence[Disturbance], t: np.ndarray) -> np.ndarray:
    """Sum of all disturbances at ``t`` (zeros when there are none), shape ``(len(t), NDIST)``."""
    rows = np.zeros((t.size, NDIST))
    for d in dists:
        if not isinstance(d, Disturbance):
            raise InvalidParameterError(f"disturbances must be Disturbance objects, "
                                        f"got {quote(d)}")
        rows += d.sample(t)
    return rows


@dataclass(frozen=True)
class Impulse(Disturbance):
    """A rectangular force pulse [N] (world frame) from ``t0`` lasting ``width`` [s]."""

    force: tuple[float, float, float] = (1.0, 0.0, 0.0)
    t0: float = 5.0
    width: float = 0.05

    _nonneg: ClassVar[tuple[str, ...]] = ("width",)

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Return the pulse rows."""
        rows = np.zeros((t.size, NDIST))
        on = ((t >= self.t0) & (t < self.t0 + self.width))[:, None]
        rows[:, D_F:D_F + 3] = np.where(on, np.asarray(self.force, dtype=float), 0.0)
        return rows

    @property
    def onset(self) -> float | None:
        """Pulse start [s]."""
        return self.t0


@dataclass(frozen=True)
class Sinusoid(Disturbance):
    """Sinusoidal force [N] (world) and torque [N·m] (body) amplitudes at ``freq`` [Hz]."""

    force: tuple[float, float, float] = (0.2, 0.0, 0.0)
    torque: tuple[float, float, float] = (0.0, 0.0, 0.0)
    freq: float = 0.5
    t0: float = 0.0

    _nonneg: ClassVar[tuple[str, ...]] = ("freq",)

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Return the sinusoid rows (zero before ``t0``)."""
        rows = np.zeros((t.size, NDIST))
        wave = np.where(t >= self.t0, np.sin(2 * np.pi * self.freq * (t - self.t0)), 0.0)
        rows[:, D_F:D_F + 3] = wave[:, None] * np.asarray(self.force, dtype=float)
        rows[:, D_TAU:D_TAU + 3] = wave[:, None] * np.asarray(self.torque, dtype=float)
        return rows

    @property
    def onset(self) -> float | None:
        """Start [s]."""
        return self.t0


@dataclass(frozen=True)
class DrydenWind(Disturbance):
    """Turbulent wind velocity [m/s] (world frame), first-order Dryden form, seeded.

    Each axis is the Dryden longitudinal shaping filter ``σ √(2τ) / (1 + τ s)`` driven by
    white noise (MIL-F-8785C), with ``τ = L / V`` from the scale length ``L`` [m] and
    airspeed ``V`` [m/s], discretised exactly on the sample grid; plus a ``mean`` wind.
    It acts through drag: force ``kt (v_wind − v)``, so it needs ``kt > 0``.
    """

    mean: tuple[float, float, float] = (1.0, 0.0, 0.0)
    sigma: tuple[float, float, float] = (1.0, 1.0, 0.5)
    length: float = 50.0
    airspeed: float = 5.0
    seed: int = 0

    _nonneg: ClassVar[tuple[str, ...]] = ("sigma",)
    _positive: ClassVar[tuple[str, ...]] = ("length", "airspeed")

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Return wind rows; the same seed and grid give the same gusts."""
        rows = np.zeros((t.size, NDIST))
        if t.size == 0:
            return rows
        tau = self.length / self.airspeed
        dt = float(t[1] - t[0]) if t.size > 1 else 0.0
        a = np.exp(-dt / tau)
        rng = np.random.default_rng(self.seed)
        noise = rng.standard_normal((t.size, 3)) * np.sqrt(1.0 - a * a)
        sig = np.asarray(self.sigma, dtype=float)
        w0 = rng.standard_normal(3)
        # AR(1) w[k] = a w[k-1] + n[k]: exact sampling of the first-order filter
        from scipy.signal import lfilter  # half a second to import: only when needed

        w, _ = lfilter([1.0], [1.0, -a], noise, axis=0, zi=(a * w0)[None, :])
        rows[:, D_WIND:D_WIND + 3] = np.asarray(self.mean, dtype=float) + sig * w
        return rows
