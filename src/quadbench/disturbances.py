"""Time-dependent disturbances (docs/model.md §7), evaluated by the engine at every RK4 half step.

Each disturbance is a frozen dataclass whose :meth:`Disturbance.sample` returns rows of
shape ``(n, NDIST)``: force in the world frame [N], torque in the body frame [N·m] and wind
velocity in the world frame [m/s] (acting through the drag coefficient ``kt``).
Disturbances add up. The run's disturbance scale multiplies force and torque columns.

The deterministic ones (ramp, step, impulse, sinusoid) are also a *program* row that the
compiled engine evaluates itself (:func:`dist_eval`), so a run needs no table for them;
stochastic wind and a user's own disturbance classes are sampled once on the half-step
grid into a table that the engine reads.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from ._checks import check_fields
from .errors import InvalidParameterError, quote
from .layout import D_F, D_WIND, NDIST

__all__ = [
    "DISTURBANCES",
    "ConstantForce",
    "Disturbance",
    "DrydenWind",
    "Impulse",
    "PaperRamp",
    "Sinusoid",
    "programs",
    "sample_all",
]

# program rows: kind, start time, then the kind's parameters
DK_RAMP, DK_STEP, DK_IMPULSE, DK_SINE = 1, 2, 3, 4
NDPROG = 10


@njit(cache=True, forceinline=True, error_model="numpy")
def dist_eval(dprog, table, row, t, out, o):
    """Write the summed disturbance (NDIST values) at half step ``row``, time ``t`` [s].

    Parameters
    ----------
    dprog : ndarray (n, NDPROG)
        Program rows (see :meth:`Disturbance.program`), summed in order.
    table : ndarray (0 or rows, NDIST)
        Sampled rows of the disturbances without a program, added last.
    row : int
        Half-step index (``t = row · dt/2``) into ``table``.
    t : float
        Time [s].
    out : ndarray
        Output: ``out[o:o + NDIST]`` (force W [N], torque B [N·m], wind W [m/s]).
    o : int
        First output slot.
    """
    for i in range(NDIST):
        out[o + i] = 0.0
    for j in range(dprog.shape[0]):
        kind = dprog[j, 0]
        t0 = dprog[j, 1]
        if kind == DK_RAMP:
            f = min(max(dprog[j, 2] * (t - t0), 0.0), dprog[j, 3])
            for i in range(3):
                out[o + D_F + i] += f
        elif kind == DK_STEP:
            if t >= t0:
                for i in range(6):
                    out[o + D_F + i] += dprog[j, 2 + i]
        elif kind == DK_IMPULSE:
            if t >= t0 and t < t0 + dprog[j, 2]:
                for i in range(3):
                    out[o + D_F + i] += dprog[j, 3 + i]
        elif kind == DK_SINE:
            if t >= t0:
                wave = math.sin(2.0 * math.pi * dprog[j, 2] * (t - t0))
                for i in range(6):
                    out[o + D_F + i] += wave * dprog[j, 3 + i]
    if table.shape[0] > 0:
        for i in range(NDIST):
            out[o + i] += table[row, i]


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
        prog = self.program()
        if prog is None:
            raise NotImplementedError(
                f"{type(self).__name__} must implement sample(t) -> (len(t), NDIST) rows")
        t = np.ascontiguousarray(t, dtype=float).reshape(-1)
        rows = np.zeros((t.size, NDIST))
        _sample_program(prog.reshape(1, NDPROG), t, rows)
        return rows

    @property
    def onset(self) -> float | None:
        """Time the disturbance starts [s], if it has one."""
        return None

    def program(self) -> np.ndarray | None:
        """Return the row (NDPROG,) :func:`dist_eval` evaluates, or None (sampled as a table).

        Only the built-in deterministic classes themselves have one; a subclass is sampled
        from its own :meth:`sample`.
        """
        return None

    def _row(self, kind: int, t0: float, *params: float) -> np.ndarray:
        row = np.zeros(NDPROG)
        row[0], row[1] = kind, t0
        row[2:2 + len(params)] = params
        return row


@dataclass(frozen=True)
class PaperRamp(Disturbance):
    """The paper's ramp: F_i = min(rate (t − t0), limit) N for t ≥ t0 on x, y and z.

    Defaults are the paper's 9 N/s from t0 = 10 s saturating at 9 N (docs/model.md §7).
    """

    rate: float = 9.0
    limit: float = 9.0
    t0: float = 10.0

    _nonneg: ClassVar[tuple[str, ...]] = ("rate", "limit")

    @property
    def onset(self) -> float | None:
        """Ramp start [s]."""
        return self.t0

    def program(self) -> np.ndarray | None:
        """Return the program row (see :meth:`Disturbance.program`)."""
        return self._row(DK_RAMP, self.t0, self.rate, self.limit) \
            if type(self) is PaperRamp else None


@dataclass(frozen=True)
class ConstantForce(Disturbance):
    """A force [N] (world frame) and torque [N·m] (body frame) switched on at ``t0`` [s]."""

    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque: tuple[float, float, float] = (0.0, 0.0, 0.0)
    t0: float = 0.0

    @property
    def onset(self) -> float | None:
        """Switch-on time [s]."""
        return self.t0

    def program(self) -> np.ndarray | None:
        """Return the program row (see :meth:`Disturbance.program`)."""
        return self._row(DK_STEP, self.t0, *self.force, *self.torque) \
            if type(self) is ConstantForce else None


@njit(cache=True, error_model="numpy")
def _sample_program(dprog, t, rows):
    empty = np.zeros((0, NDIST))
    for k in range(t.size):
        dist_eval(dprog, empty, 0, t[k], rows[k], 0)


def sample_all(dists: Sequence[Disturbance], t: np.ndarray) -> np.ndarray:
    """Sum of all disturbances at ``t`` (zeros when there are none), shape ``(len(t), NDIST)``."""
    rows = np.zeros((t.size, NDIST))
    for d in dists:
        if not isinstance(d, Disturbance):
            raise InvalidParameterError(f"disturbances must be Disturbance objects, "
                                        f"got {quote(d)}")
        rows += d.sample(t)
    return rows


def programs(dists: Sequence[Disturbance], half_steps: int,
             dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Split disturbances into engine program rows and a table of the others.

    Returns ``(dprog (n, NDPROG), table)``: ``table`` is ``(0, NDIST)`` when every
    disturbance has a program, else the sum of the others sampled at
    ``row · dt/2`` for ``row < half_steps``.
    """
    rows = [p for d in dists if (p := d.program()) is not None]
    rest = [d for d in dists if d.program() is None]
    dprog = np.array(rows, dtype=float).reshape(-1, NDPROG)
    table = (sample_all(rest, np.arange(half_steps) * (0.5 * dt)) if rest
             else np.zeros((0, NDIST)))
    return dprog, np.ascontiguousarray(table)


@dataclass(frozen=True)
class Impulse(Disturbance):
    """A rectangular force pulse [N] (world frame) from ``t0`` lasting ``width`` [s]."""

    force: tuple[float, float, float] = (1.0, 0.0, 0.0)
    t0: float = 5.0
    width: float = 0.05

    _nonneg: ClassVar[tuple[str, ...]] = ("width",)

    @property
    def onset(self) -> float | None:
        """Pulse start [s]."""
        return self.t0

    def program(self) -> np.ndarray | None:
        """Return the program row (see :meth:`Disturbance.program`)."""
        return self._row(DK_IMPULSE, self.t0, self.width, *self.force) \
            if type(self) is Impulse else None


@dataclass(frozen=True)
class Sinusoid(Disturbance):
    """Sinusoidal force [N] (world) and torque [N·m] (body) amplitudes at ``freq`` [Hz]."""

    force: tuple[float, float, float] = (0.2, 0.0, 0.0)
    torque: tuple[float, float, float] = (0.0, 0.0, 0.0)
    freq: float = 0.5
    t0: float = 0.0

    _nonneg: ClassVar[tuple[str, ...]] = ("freq",)

    @property
    def onset(self) -> float | None:
        """Start [s]."""
        return self.t0

    def program(self) -> np.ndarray | None:
        """Return the program row (see :meth:`Disturbance.program`)."""
        return self._row(DK_SINE, self.t0, self.freq, *self.force, *self.torque) \
            if type(self) is Sinusoid else None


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


DISTURBANCES: dict[str, type[Disturbance]] = {
    "paper-ramp": PaperRamp,
    "constant": ConstantForce,
    "impulse": Impulse,
    "sinusoid": Sinusoid,
    "dryden": DrydenWind,
}
"""Disturbance types by name (``quadbench list``); each class documents its fields."""
