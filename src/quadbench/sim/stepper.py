"""Drive the compiled plant from Python: user-written controllers and the Gymnasium env.

:class:`PlantStepper` advances a prepared run's plant one control period at a time with the
same compiled mixer, RK4 and disturbances as :func:`quadbench._core.engine.run_impl`;
:func:`simulate_policy` runs a Python callable as the controller and returns a
:class:`SimResult` with the usual metrics, so a controller written by a user is scored
exactly like the built-in ones.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._checks import safe_name, vector
from .._core.interface import PLANT_FULL, PLANT_PAPER
from .._core.kernels import wrapped
from ..control.allocation import wrap_angle
from ..dynamics.rigid_body import paper_to_state, state_to_paper
from ..errors import InvalidParameterError, quote
from ..layout import NAUX, NS, NU, NX, R_P, R_PSI, R_V, X_PHI, X_PSI, X_THETA, X_X, X_Y, X_Z
from ..metrics import (
    O_COLLAPSE_GRACE,
    O_COLLAPSE_RADIUS,
    O_COLLAPSE_TILT,
    O_ROTOR_REACTION,
    O_WEIGHT,
    metrics_from_log,
)
from ..results import ExitStatus, SimResult
from ..scenarios import Scenario
from .setup import RunSetup, prepare

__all__ = ["Policy", "PlantStepper", "simulate_policy", "step_lanes"]


def step_lanes(plant: int, *args: Any) -> None:
    """Advance ``N`` plants ``n_sub`` RK4 steps with their commands held (no controller).

    The counterpart of the engine's loop body for Python-side controllers (user policies,
    :class:`PlantStepper`): the same mixer, right-hand sides, RK4 and disturbance program,
    compiled once per plant (:func:`quadbench._core.integrate.step_lanes_impl`).

    Parameters
    ----------
    plant : int
        ``PLANT_PAPER`` or ``PLANT_FULL``.
    *args
        The arguments of :data:`quadbench._core.interface.STEP`, in its order: physical,
        p_plant, eff, s (N, NS) and trig (N, 6) advanced in place (keep trig with s from
        call to call), u_cmd (N, 4), dprog, dtable, row0, dist_scale (N, NDIST), dt [s],
        n_sub, rotor_reaction, first, flags (N,) (output).
    """
    # a compiled entry per plant: a literal argument passed from Python would re-dispatch
    # on every call
    wrapped("step", plant, 1)(*args)

Policy = Callable[[float, np.ndarray, np.ndarray], Sequence[float]]
"""``policy(t [s], x_measured (12,), reference row (NREF,)) -> U (4,) [N, N, N, N·m]``."""


class PlantStepper:
    """Step the plant of a :class:`RunSetup` one control period at a time.

    Parameters
    ----------
    setup : RunSetup
        From :func:`quadbench.sim.prepare` (the controller in it is not used).
    """

    def __init__(self, setup: RunSetup) -> None:
        if not isinstance(setup, RunSetup):
            raise InvalidParameterError(f"setup must be a RunSetup (from quadbench.sim.prepare), "
                                        f"got {type(setup).__name__} {quote(setup, 80)}")
        self.setup = setup
        self._s2 = np.zeros((1, NS))
        self._trig2 = np.zeros((1, 6))  # the RK4's sines and cosines (paper plant)
        self._s = self._s2[0]
        self._x = np.zeros(NX)
        self._u2 = np.zeros((1, NU))
        self._scale2 = setup.dist_scale[None, :].copy()
        self._flags = np.zeros(1, dtype=np.int64)
        self.k = 0
        self._first = True
        self.reset()

    def reset(self, x0: np.ndarray | None = None) -> np.ndarray:
        """Start again at ``x0`` (paper order, default the setup's); return the state."""
        x = self.setup.x0 if x0 is None else vector("x0", x0, NX)
        self._s[:] = 0.0
        if self.setup.plant == PLANT_PAPER:
            self._s[:NX] = x
        else:
            paper_to_state(x, self._s)
        self.k = 0
        self._first = True
        return self.state

    @property
    def state(self) -> np.ndarray:
        """True paper-order state (12,), a copy."""
        if self.setup.plant == PLANT_FULL:
            state_to_paper(self._s, self._x)
            return self._x.copy()
        return self._s[:NX].copy()

    @property
    def t(self) -> float:
        """Time [s]."""
        return self.k * self.setup.dt

    @property
    def reference(self) -> np.ndarray:
        """Reference row (NREF,) at the current time."""
        return self.setup.reference(np.array([self.t]))[0]

    @property
    def done(self) -> bool:
        """True once the scenario's duration is reached."""
        return self.k >= self.setup.n_steps

    def step(self, u: Sequence[float] | np.ndarray) -> int:
        """Hold ``u`` for one control period (or up to the end); return actuator flags."""
        self._u2[0] = _command(u, "u")
        n = min(self.setup.ctrl_every, self.setup.n_steps - self.k)
        if n <= 0:
            raise InvalidParameterError("the run is over; call reset()")
        st = self.setup
        reaction = bool(st.opts[O_ROTOR_REACTION] != 0.0)
        step_lanes(st.plant, st.physical, st.p_plant, st.eff, self._s2, self._trig2, self._u2,
                   st.dprog, st.dtable, 2 * self.k, self._scale2, st.dt, n, reaction,
                   self._first, self._flags)
        self._first = False
        self.k += n
        return int(self._flags[0])

    def finite(self) -> bool:
        """Return whether the plant state is still finite."""
        return bool(np.all(np.isfinite(self._s)))


_EXPECTED = f"{NU} finite real numbers U1..U4 (a sequence or an array of shape ({NU},))"


def _command(out: Any, label: str) -> np.ndarray:
    """Return a command ``U`` as a float64 array of shape (4,), or raise naming ``label``."""
    if isinstance(out, str | bytes | dict) or out is None:
        got = f"{type(out).__name__} {quote(out, 80)}"
    else:
        try:
            raw = np.asarray(out)
        except Exception:  # ragged nesting, or an object whose __array__ fails
            raw = None
        if raw is not None and raw.dtype.kind in "iuf" and raw.shape == (NU,):
            u = raw.astype(float)
            if np.all(np.isfinite(u)):
                return u
            got = f"non-finite values {quote(u.tolist(), 120)}"
        elif raw is None:
            got = f"{type(out).__name__} {quote(out, 80)}"
        else:
            got = f"{type(out).__name__} of dtype {raw.dtype} and shape {raw.shape}"
    raise InvalidParameterError(f"{label} must be {_EXPECTED}, got {got}")


def simulate_policy(policy: Policy, scenario: str | Scenario, *, name: str = "custom",
                    **overrides: Any) -> SimResult:
    """Simulate a Python controller ``policy`` on ``scenario``; same metrics as built-ins.

    Parameters
    ----------
    policy : callable
        ``policy(t, x_measured, ref_row) -> U`` (four finite numbers), called once per
        control period with copies of the state and the reference row (changing them
        changes nothing else); measured state carries the scenario's sensor noise (a NumPy
        generator seeded by ``seed``).
    scenario : str or Scenario
        As for :func:`quadbench.simulate`.
    name : str
        Controller label stored in the result (a name as registries take them: lowercase
        letters, digits, ``-`` and ``_``).
    **overrides
        As for :func:`quadbench.simulate` (``gains`` excluded).

    Raises
    ------
    QuadbenchError
        For a policy that is not callable or returns anything but four finite numbers, and
        for bad names or values as :func:`quadbench.simulate`. What the policy raises
        itself propagates unchanged (it is the caller's code).
    """
    if not callable(policy):
        raise InvalidParameterError(f"policy must be a callable policy(t, x, ref) -> U, got "
                                    f"{type(policy).__name__} {quote(policy, 80)}")
    safe_name("name", name)
    if "gains" in overrides:
        raise InvalidParameterError("gains do not apply to a Python policy")
    overrides.pop("log_every", None)
    setup = prepare("open-loop", scenario, **overrides)
    stepper = PlantStepper(setup)
    rng = np.random.default_rng(setup.seed)
    radius = setup.opts[O_COLLAPSE_RADIUS]
    grace = setup.opts[O_COLLAPSE_GRACE]
    tilt = setup.opts[O_COLLAPSE_TILT]
    ts: list[float] = []
    xs: list[np.ndarray] = []
    us: list[np.ndarray] = []
    status = ExitStatus.OK
    stop = setup.n_steps
    while True:
        x = stepper.state
        t = stepper.t
        r = stepper.reference
        if not (stepper.finite() and np.all(np.isfinite(x))):
            status, stop = ExitStatus.DIVERGED, stepper.k
            break
        e = math.sqrt((r[R_P] - x[X_X]) ** 2 + (r[R_P + 1] - x[X_Y]) ** 2
                      + (r[R_P + 2] - x[X_Z]) ** 2)
        if abs(x[X_PHI]) >= tilt or abs(x[X_THETA]) >= tilt or (t >= grace and e > radius):
            status, stop = ExitStatus.COLLAPSED, stepper.k
            break
        if stepper.done:
            break
        # the policy gets its own arrays: the logged state stays the plant's (12 floats)
        xm = x + setup.noise_std * rng.standard_normal(NX) if np.any(setup.noise_std) \
            else x.copy()
        u = _command(policy(t, xm, r.copy()), f"the policy's result at t = {t:g} s")
        ts.append(t)
        xs.append(x)
        us.append(u)
        stepper.step(u)
    t_arr = np.array(ts)
    x_arr = np.array(xs).reshape(-1, NX)
    u_arr = np.array(us).reshape(-1, NU)
    ref = setup.reference(t_arr)
    err = np.column_stack([ref[:, R_P] - x_arr[:, X_X], ref[:, R_P + 1] - x_arr[:, X_Y],
                           ref[:, R_P + 2] - x_arr[:, X_Z],
                           [wrap_angle(v) for v in ref[:, R_PSI] - x_arr[:, X_PSI]]])
    metrics = metrics_from_log(t_arr, err, u_arr, setup.dt * setup.ctrl_every,
                               0.9 * setup.n_steps * setup.dt, vref=ref[:, R_V:R_V + 2],
                               weight=float(setup.opts[O_WEIGHT]),
                               settle_start=float(grace)) if t_arr.size else {}
    config = {**setup.config, "controller": name, "gains": {}}
    return SimResult(controller=name, scenario=setup.scenario, t=t_arr, x=x_arr, u=u_arr,
                     _ref=ref, aux=np.zeros((t_arr.size, NAUX)), s=np.zeros((t_arr.size, NS)),
                     metrics=metrics, status=status,
                     collapse_time=None if status is ExitStatus.OK else stop * setup.dt,
                     config=config)
