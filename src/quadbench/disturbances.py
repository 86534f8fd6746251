"""Time-dependent disturbances (SPEC §7), sampled on the half-step grid for the engine.

Each disturbance is a frozen dataclass whose :meth:`sample` returns rows of shape
``(n, NDIST)``: force in the world frame [N], torque in the body frame [N·m] and wind
velocity in the world frame [m/s] (acting through the drag coefficient ``kt``).
Disturbances add up. The run's disturbance scale multiplies force and torque columns.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from .errors import InvalidParameterError
from .layout import D_F, D_TAU, NDIST

__all__ = ["ConstantForce", "Disturbance", "PaperRamp", "sample_all"]


@dataclass(frozen=True)
class Disturbance:
    """Base class of time-only disturbances."""

    def __post_init__(self) -> None:
        for f in fields(self):
            v = np.asarray(getattr(self, f.name), dtype=float)
            if not np.all(np.isfinite(v)):
                raise InvalidParameterError(
                    f"{type(self).__name__}.{f.name} must be finite, got {getattr(self, f.name)!r}"
                )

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
        rows += d.sample(t)
    return rows
