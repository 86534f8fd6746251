"""Reference trajectories with analytic derivatives (docs/model.md §6).

Each trajectory is a frozen dataclass whose :meth:`Trajectory.sample` returns reference rows
(shape ``(n, NREF)``, world frame, z up): position [m], velocity [m/s], acceleration
[m/s²], jerk [m/s³], snap [m/s⁴], yaw ψd [rad] and its derivatives.

The built-in trajectories are also a *program*: a short float64 vector (and, for
waypoints, the polynomial coefficients) that the compiled engine evaluates itself at
each control instant with :func:`ref_eval`, so a run needs no reference table at all.
A user's own trajectory (a subclass that implements ``_position_derivatives`` in NumPy)
has no program; the engine then reads a table sampled once at the control instants.
Both paths give the engine the same rows as :meth:`Trajectory.sample`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numba import njit

from ._checks import check_fields
from ._jit.kmath import fast_sincos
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

# trajectory program: kind, then yaw and the attitude-mode block, then the kind's
# parameters (TERMS: per axis c, v, and two sinusoids A, ω, φ: p = c + v t + Σ A sin(ωt + φ);
# STEP: start xyz, end xyz, switch time; POLY: the segment count, with times and
# coefficients in the data vector)
TK_TABLE, TK_TERMS, TK_STEP, TK_POLY = 0, 1, 2, 3
T_KIND, T_PSI, T_ATT, T_PHI, T_THETA, T_PAR = 0, 1, 2, 3, 4, 5
_AXIS = 12
NTRAJ = T_PAR + 3 * _AXIS
_DEG = 7  # minimum snap: Euler–Lagrange gives degree-7 polynomials, C⁶ at waypoints


@njit(cache=True, forceinline=True, error_model="numpy")
def ref_eval(traj, tdata, table, c, t, r):
    """Write the reference row (NREF,) at time ``t`` [s] into ``r``.

    Parameters
    ----------
    traj : ndarray (NTRAJ,)
        Trajectory program (see :meth:`Trajectory.program`); ``traj[T_KIND] == TK_TABLE``
        reads row ``c`` of ``table`` instead.
    tdata : ndarray
        Waypoint times, then polynomial coefficients (segment, power, axis), for
        ``TK_POLY``.
    table : ndarray (rows, NREF)
        Reference rows at the control instants (table kind only).
    c : int
        Index of the control instant (table kind only).
    t : float
        Time [s].
    r : ndarray (NREF,)
        Output row.
    """
    kind = traj[T_KIND]
    if kind == TK_TABLE:
        for i in range(NREF):
            r[i] = table[c, i]
        return
    for i in range(NREF):
        r[i] = 0.0
    if kind == TK_TERMS:
        # sin and cos of ωt + φ by angle addition from sin ωt, cos ωt and the program's
        # sin φ, cos φ: one evaluation per distinct frequency (the helix's two axes
        # share one), and no rounding of the argument ωt + φ
        w_known = math.nan
        s_wt = 0.0
        c_wt = 1.0
        for a in range(3):
            o = T_PAR + _AXIS * a
            pos = traj[o] + traj[o + 1] * t
            vel = traj[o + 1]
            acc = 0.0
            jerk = 0.0
            snap = 0.0
            for term in range(2):
                amp = traj[o + 2 + 3 * term]
                if amp != 0.0:
                    w = traj[o + 3 + 3 * term]
                    if w != w_known:
                        s_wt, c_wt = fast_sincos(w * t)
                        w_known = w
                    s_ph = traj[o + 8 + 2 * term]
                    c_ph = traj[o + 9 + 2 * term]
                    sn = s_wt * c_ph + c_wt * s_ph
                    cs = c_wt * c_ph - s_wt * s_ph
                    aw = amp * w
                    aw2 = aw * w
                    aw3 = aw2 * w
                    pos += amp * sn
                    vel += aw * cs
                    acc -= aw2 * sn
                    jerk -= aw3 * cs
                    snap += aw3 * w * sn
            r[R_P + a] = pos
            r[R_V + a] = vel
            r[R_A + a] = acc
            r[R_J + a] = jerk
            r[R_S + a] = snap
    elif kind == TK_STEP:
        o = T_PAR if t < traj[T_PAR + 6] else T_PAR + 3
        for a in range(3):
            r[R_P + a] = traj[o + a]
    elif kind == TK_POLY:
        nseg = int(traj[T_PAR])
        t0 = tdata[0]
        t1 = tdata[nseg]
        tc = min(max(t, t0), t1)
        seg = 0
        while seg < nseg - 1 and tc >= tdata[seg + 1]:
            seg += 1
        tau = tc - tdata[seg]
        held = t < t0 or t > t1
        base = nseg + 1 + seg * (_DEG + 1) * 3
        for order in range(5):
            if held and order > 0:
                break
            for a in range(3):
                v = 0.0
                pw = 1.0
                for i in range(order, _DEG + 1):
                    fac = 1.0
                    for f in range(i - order + 1, i + 1):
                        fac *= f
                    v += fac * pw * tdata[base + i * 3 + a]
                    pw *= tau
                r[R_P + 3 * order + a] = v
    r[R_PSI] = traj[T_PSI]
    r[R_ATT_MODE] = traj[T_ATT]
    r[R_PHI] = traj[T_PHI]
    r[R_THETA] = traj[T_THETA]


@njit(cache=True, error_model="numpy")
def _sample_program(traj, tdata, t, rows):
    empty = np.zeros((0, NREF))
    for k in range(t.size):
        ref_eval(traj, tdata, empty, 0, t[k], rows[k])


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
        t = np.ascontiguousarray(t, dtype=float).reshape(-1)
        # the built-in program even for a subclass that calls super().sample(t)
        prog = (self._own_program() if type(self)._position_derivatives
                is Trajectory._position_derivatives else None)
        rows = np.zeros((t.size, NREF))
        if prog is not None:
            _sample_program(prog[0], prog[1], t, rows)
            return rows
        derivs = self._position_derivatives(t)  # (5, n, 3)
        for d, slot in enumerate((R_P, R_V, R_A, R_J, R_S)):
            rows[:, slot:slot + 3] = derivs[d]
        rows[:, R_PSI] = self.psi
        return rows

    def program(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Return ``(traj, tdata)`` for :func:`ref_eval`, or None (sampled as a table).

        A built-in trajectory has a program, evaluated inside the compiled engine. A
        subclass that overrides :meth:`sample` or ``_position_derivatives`` has none: the
        engine then reads a table of its own :meth:`sample` at the control instants.
        """
        cls: Any = type(self)
        owner: Any = next((c for c in cls.__mro__ if "_own_program" in c.__dict__), Trajectory)
        if owner is Trajectory or cls.sample is not Trajectory.sample or (
                cls._position_derivatives is not owner._position_derivatives):
            return None
        return self._own_program()

    def _own_program(self) -> tuple[np.ndarray, np.ndarray] | None:
        # the program of the built-in class that defines it (subclasses: see program())
        return None

    def _position_derivatives(self, t: np.ndarray) -> np.ndarray:
        raise NotImplementedError(
            f"{type(self).__name__} must implement _position_derivatives(t) -> (5, n, 3)")

    def _program(self, kind: int, params: Sequence[float] = (),
                 tdata: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        traj = np.zeros(NTRAJ)
        traj[T_KIND] = kind
        traj[T_PSI] = self.psi
        traj[T_PAR:T_PAR + len(params)] = params
        return traj, (np.zeros(1) if tdata is None else tdata)


def _terms(x: Sequence[float], y: Sequence[float], z: Sequence[float]) -> list[float]:
    """Program parameters of three axes given as (c, v, A1, ω1, φ1[, A2, ω2, φ2]).

    Each axis takes :data:`_AXIS` slots: those eight (zeros for missing terms), then
    sin φ1, cos φ1, sin φ2, cos φ2.
    """
    out: list[float] = []
    for axis in (x, y, z):
        p = list(axis) + [0.0] * (8 - len(axis))
        out.extend(p + [math.sin(p[4]), math.cos(p[4]), math.sin(p[7]), math.cos(p[7])])
    return out


@dataclass(frozen=True)
class Helix(Trajectory):
    """The paper's helix: x = R sin(ωt), y = R cos(ωt), z = c t (R 8 m, ω 0.1 rad/s, c 0.2 m/s)."""

    radius: float = 8.0
    omega: float = 0.1
    climb: float = 0.2

    _nonneg: ClassVar[tuple[str, ...]] = ("radius",)

    def _own_program(self) -> tuple[np.ndarray, np.ndarray] | None:
        return self._program(TK_TERMS, _terms((0.0, 0.0, self.radius, self.omega, 0.0),
                                              (0.0, 0.0, self.radius, self.omega, math.pi / 2),
                                              (0.0, self.climb)))


@dataclass(frozen=True)
class Hover(Trajectory):
    """Hold a point ``(x, y, z)`` [m]."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0

    def _own_program(self) -> tuple[np.ndarray, np.ndarray] | None:
        return self._program(TK_TERMS, _terms((self.x,), (self.y,), (self.z,)))


@dataclass(frozen=True)
class Step(Trajectory):
    """Hold ``start`` [m], then jump to ``end`` [m] at ``t_step`` [s] (derivatives zero)."""

    start_point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    end_point: tuple[float, float, float] = (1.0, 1.0, 1.0)
    t_step: float = 1.0

    def _own_program(self) -> tuple[np.ndarray, np.ndarray] | None:
        return self._program(TK_STEP, (*self.start_point, *self.end_point, self.t_step))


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

    def _own_program(self) -> tuple[np.ndarray, np.ndarray] | None:
        return self._program(TK_TERMS, _terms(
            (self.cx, 0.0, self.radius, self.omega, math.pi / 2),
            (self.cy, 0.0, self.radius, self.omega, 0.0), (self.z,)))


@dataclass(frozen=True)
class Lemniscate(Trajectory):
    """Figure eight (Gerono): x = A sin(ωt), y = (A/2) sin(2ωt), z constant [m]."""

    amplitude: float = 2.0
    omega: float = 0.5
    z: float = 1.0

    _nonneg: ClassVar[tuple[str, ...]] = ("amplitude",)

    def _own_program(self) -> tuple[np.ndarray, np.ndarray] | None:
        return self._program(TK_TERMS, _terms(
            (0.0, 0.0, self.amplitude, self.omega, 0.0),
            (0.0, 0.0, 0.5 * self.amplitude, 2.0 * self.omega, 0.0), (self.z,)))


@dataclass(frozen=True)
class AttitudeHold(Trajectory):
    """Attitude regulation: hold roll φ and pitch θ [rad] (and ψ), altitude ``z`` [m].

    Rows carry the attitude-mode flag, so cascade controllers skip their position loop and
    regulate the attitude with exact (zero) reference derivatives.
    """

    phi: float = 0.0
    theta: float = 0.0
    z: float = 0.0

    def _own_program(self) -> tuple[np.ndarray, np.ndarray] | None:
        traj, tdata = self._program(TK_TERMS, _terms((0.0,), (0.0,), (self.z,)))
        traj[T_ATT] = 1.0
        traj[T_PHI] = self.phi
        traj[T_THETA] = self.theta
        return traj, tdata


MAX_WAYPOINTS = 500
"""Most points of a :class:`Waypoints` path (its linear system has 8 unknowns per segment)."""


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

    def _own_program(self) -> tuple[np.ndarray, np.ndarray] | None:
        tdata = np.concatenate([np.asarray(self.times, dtype=float),
                                np.ascontiguousarray(self.coeffs, dtype=float).reshape(-1)])
        return self._program(TK_POLY, (float(self.coeffs.shape[0]),), tdata)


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
