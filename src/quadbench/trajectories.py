"""Reference trajectories with analytic derivatives (SPEC §6).

Each trajectory is a frozen dataclass whose :meth:`sample` returns reference rows
(shape ``(n, NREF)``, world frame, z up): position [m], velocity [m/s], acceleration
[m/s²], jerk [m/s³], snap [m/s⁴], yaw ψd [rad] and its derivatives. Sampling happens
once per run, outside the compiled loop, so any trajectory (analytic, polynomial or
loaded from a file) runs at full speed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ._checks import check_fields
from .errors import InvalidParameterError, UnknownNameError, quote
from .layout import NREF, R_A, R_ATT_MODE, R_J, R_P, R_PHI, R_PSI, R_S, R_THETA, R_V

__all__ = [
    "AttitudeHold",
    "Circle",
    "Helix",
    "Hover",
    "Lemniscate",
    "Step",
    "TRAJECTORIES",
    "Trajectory",
    "Waypoints",
    "trajectory",
]


@dataclass(frozen=True)
class Trajectory:
    """Base class: a reference for position (and derivatives) and yaw.

    Constructors check every field (finite numbers, three per point, documented signs) and
    raise :class:`~quadbench.errors.InvalidParameterError` naming the field.
    """

    psi: float = 0.0

    _nonneg: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        check_fields(self, nonneg=self._nonneg)

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Return reference rows at times ``t`` [s] (shape ``(len(t), NREF)``)."""
        t = np.asarray(t, dtype=float)
        rows = np.zeros((t.size, NREF))
        derivs = self._position_derivatives(t)  # (5, n, 3)
        for d, slot in enumerate((R_P, R_V, R_A, R_J, R_S)):
            rows[:, slot:slot + 3] = derivs[d]
        rows[:, R_PSI] = self.psi
        return rows

    def _position_derivatives(self, t: np.ndarray) -> np.ndarray:
        raise NotImplementedError


def _sinusoid(t: np.ndarray, amp: float, w: float, phase: float) -> np.ndarray:
    """Return derivatives 0..4 of ``amp sin(w t + phase)``, shape (5, n)."""
    return np.array([amp * w**n * np.sin(w * t + phase + n * math.pi / 2) for n in range(5)])


@dataclass(frozen=True)
class Helix(Trajectory):
    """The paper's helix: x = R sin(ωt), y = R cos(ωt), z = c t (R 8 m, ω 0.1 rad/s, c 0.2 m/s)."""

    radius: float = 8.0
    omega: float = 0.1
    climb: float = 0.2

    _nonneg: ClassVar[tuple[str, ...]] = ("radius",)

    def _position_derivatives(self, t: np.ndarray) -> np.ndarray:
        out = np.zeros((5, t.size, 3))
        out[:, :, 0] = _sinusoid(t, self.radius, self.omega, 0.0)
        out[:, :, 1] = _sinusoid(t, self.radius, self.omega, math.pi / 2)
        out[0, :, 2] = self.climb * t
        out[1, :, 2] = self.climb
        return out


@dataclass(frozen=True)
class Hover(Trajectory):
    """Hold a point ``(x, y, z)`` [m]."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0

    def _position_derivatives(self, t: np.ndarray) -> np.ndarray:
        out = np.zeros((5, t.size, 3))
        out[0] = (self.x, self.y, self.z)
        return out


@dataclass(frozen=True)
class Step(Trajectory):
    """Hold ``start`` [m], then jump to ``end`` [m] at ``t_step`` [s] (derivatives zero)."""

    start_point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    end_point: tuple[float, float, float] = (1.0, 1.0, 1.0)
    t_step: float = 1.0

    def _position_derivatives(self, t: np.ndarray) -> np.ndarray:
        out = np.zeros((5, t.size, 3))
        after = t >= self.t_step
        out[0] = np.where(after[:, None], np.asarray(self.end_point), np.asarray(self.start_point))
        return out


@dataclass(frozen=True)
class Circle(Trajectory):
    """Horizontal circle of ``radius`` [m] about ``(cx, cy)`` at height ``z`` [m] at ω [rad/s].

    Starts at angle 0, i.e. at ``(cx + radius, cy)``.
    """

    radius: float = 2.0
    omega: float = 0.5
    cx: float = 0.0
    cy: float = 0.0
    z: float = 1.0

    _nonneg: ClassVar[tuple[str, ...]] = ("radius",)

    def _position_derivatives(self, t: np.ndarray) -> np.ndarray:
        out = np.zeros((5, t.size, 3))
        out[:, :, 0] = _sinusoid(t, self.radius, self.omega, math.pi / 2)
        out[:, :, 1] = _sinusoid(t, self.radius, self.omega, 0.0)
        out[0, :, 0] += self.cx
        out[0, :, 1] += self.cy
        out[0, :, 2] = self.z
        return out


@dataclass(frozen=True)
class Lemniscate(Trajectory):
    """Figure eight (Gerono): x = A sin(ωt), y = (A/2) sin(2ωt), z constant [m]."""

    amplitude: float = 2.0
    omega: float = 0.5
    z: float = 1.0

    _nonneg: ClassVar[tuple[str, ...]] = ("amplitude",)

    def _position_derivatives(self, t: np.ndarray) -> np.ndarray:
        out = np.zeros((5, t.size, 3))
        out[:, :, 0] = _sinusoid(t, self.amplitude, self.omega, 0.0)
        out[:, :, 1] = _sinusoid(t, 0.5 * self.amplitude, 2.0 * self.omega, 0.0)
        out[0, :, 2] = self.z
        return out


@dataclass(frozen=True)
class AttitudeHold(Trajectory):
    """Attitude regulation: hold roll φ and pitch θ [rad] (and ψ), altitude ``z`` [m].

    Rows carry the attitude-mode flag, so cascade controllers skip their position loop and
    regulate the attitude with exact (zero) reference derivatives.
    """

    phi: float = 0.0
    theta: float = 0.0
    z: float = 0.0

    def _position_derivatives(self, t: np.ndarray) -> np.ndarray:
        out = np.zeros((5, t.size, 3))
        out[0, :, 2] = self.z
        return out

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Return attitude-mode reference rows."""
        rows = super().sample(t)
        rows[:, R_ATT_MODE] = 1.0
        rows[:, R_PHI] = self.phi
        rows[:, R_THETA] = self.theta
        return rows


MAX_WAYPOINTS = 500
"""Most points of a :class:`Waypoints` path (its linear system has 8 unknowns per segment)."""

_DEG = 7  # minimum snap: Euler–Lagrange gives degree-7 polynomials, C⁶ at waypoints


def _deriv_row(tau: float, order: int) -> np.ndarray:
    """Row r with r @ c = d^order/dt^order of sum c_i t^i at ``tau``."""
    row = np.zeros(_DEG + 1)
    for i in range(order, _DEG + 1):
        row[i] = math.factorial(i) / math.factorial(i - order) * tau ** (i - order)
    return row


@dataclass(frozen=True)
class Waypoints(Trajectory):
    """Minimum-snap polynomial through ``points`` [m] at ``times`` [s], at rest at both ends.

    With fixed segment times the minimum of ∫‖p⁽⁴⁾‖² dt is a degree-7 polynomial per
    segment with derivatives 1–6 continuous at interior waypoints, so the optimum is the
    unique solution of a square linear system (8 unknowns per segment and axis): start
    and end at rest (derivatives 1–3 zero), pass every waypoint, continuity of 1–6.
    Outside ``[times[0], times[-1]]`` the end points are held.
    """

    points: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0), (1.0, 0.0, 1.0))
    times: tuple[float, ...] = (0.0, 2.0)
    coeffs: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_fields(self)
        try:
            pts = np.asarray(self.points, dtype=float)
            ts = np.asarray(self.times, dtype=float)
        except (TypeError, ValueError):
            raise InvalidParameterError(
                f"Waypoints.points and times must be numbers, got {quote(self.points)} and "
                f"{quote(self.times)}") from None
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 2:
            raise InvalidParameterError(
                f"Waypoints.points must be at least two (x, y, z) points, got shape {pts.shape}"
            )
        if pts.shape[0] > MAX_WAYPOINTS:
            raise InvalidParameterError(
                f"Waypoints.points: {pts.shape[0]} points are more than {MAX_WAYPOINTS} (the "
                "minimum-snap system is dense); split the path into several trajectories")
        if ts.shape != (pts.shape[0],):
            raise InvalidParameterError(
                f"Waypoints.times must have one time per point ({pts.shape[0]}), got {ts.shape}"
            )
        if not (np.all(np.isfinite(pts)) and np.all(np.isfinite(ts))):
            raise InvalidParameterError("Waypoints.points and times must be finite")
        object.__setattr__(self, "points", tuple(tuple(float(v) for v in p) for p in pts))
        object.__setattr__(self, "times", tuple(float(v) for v in ts))
        if np.any(np.diff(ts) <= 0):
            raise InvalidParameterError(
                f"Waypoints.times must increase strictly, got {ts.tolist()}"
            )
        object.__setattr__(self, "coeffs", self._solve(pts, ts))

    @staticmethod
    def _solve(pts: np.ndarray, ts: np.ndarray) -> np.ndarray:
        nseg = pts.shape[0] - 1
        ncoef = _DEG + 1
        durations = np.diff(ts)
        a = np.zeros((ncoef * nseg, ncoef * nseg))
        b = np.zeros((ncoef * nseg, 3))
        row = 0

        def put(seg: int, vec: np.ndarray, rhs: np.ndarray | float, sign: float = 1.0) -> None:
            a[row, seg * ncoef:(seg + 1) * ncoef] += sign * vec
            b[row] = rhs

        for order in range(4):  # start: position, then at rest
            put(0, _deriv_row(0.0, order), pts[0] if order == 0 else 0.0)
            row += 1
        for order in range(4):  # end
            put(nseg - 1, _deriv_row(durations[-1], order), pts[-1] if order == 0 else 0.0)
            row += 1
        for j in range(1, nseg):
            put(j - 1, _deriv_row(durations[j - 1], 0), pts[j])
            row += 1
            put(j, _deriv_row(0.0, 0), pts[j])
            row += 1
            for order in range(1, 7):
                put(j - 1, _deriv_row(durations[j - 1], order), 0.0)
                a[row, j * ncoef:(j + 1) * ncoef] -= _deriv_row(0.0, order)
                row += 1
        coef = np.linalg.solve(a, b)
        return coef.reshape(nseg, ncoef, 3)

    def snap_cost(self) -> float:
        """Return ∫‖p⁽⁴⁾‖² dt over the whole path [m²/s⁷]."""
        total = 0.0
        for seg, dur in enumerate(np.diff(np.asarray(self.times, dtype=float))):
            tau = np.linspace(0.0, dur, 2001)
            snap = np.array([[_deriv_row(x, 4) @ self.coeffs[seg, :, ax] for ax in range(3)]
                             for x in tau])
            total += float(np.trapezoid(np.sum(snap**2, axis=1), tau))
        return total

    def _position_derivatives(self, t: np.ndarray) -> np.ndarray:
        ts = np.asarray(self.times, dtype=float)
        tc = np.clip(t, ts[0], ts[-1])
        seg = np.clip(np.searchsorted(ts, tc, side="right") - 1, 0, len(ts) - 2)
        tau = tc - ts[seg]
        out = np.zeros((5, t.size, 3))
        powers = np.arange(_DEG + 1)
        held = (t < ts[0]) | (t > ts[-1])
        for order in range(5):
            fac = np.array([math.factorial(i) / math.factorial(i - order) if i >= order else 0.0
                            for i in powers])
            expo = np.clip(powers - order, 0, None)
            basis = fac[None, :] * tau[:, None] ** expo[None, :]  # (n, 8)
            vals = np.einsum("nk,nkd->nd", basis, self.coeffs[seg])
            if order > 0:
                vals[held] = 0.0
            out[order] = vals
        return out


TRAJECTORIES: dict[str, Callable[..., Trajectory]] = {
    "helix": Helix,
    "hover": Hover,
    "step": Step,
    "circle": Circle,
    "lemniscate": Lemniscate,
    "waypoints": Waypoints,
    "attitude": AttitudeHold,
}


def trajectory(name: str, **kwargs: float | Sequence[float]) -> Trajectory:
    """Build the trajectory called ``name`` with keyword parameters."""
    if not isinstance(name, str) or name not in TRAJECTORIES:
        raise UnknownNameError("trajectory", name, sorted(TRAJECTORIES))
    factory = TRAJECTORIES[name]
    try:
        return factory(**kwargs)
    except TypeError as exc:
        raise InvalidParameterError(f"bad parameters for trajectory {quote(name)}: {exc}") \
            from None
