"""Closed-loop damping of a controller's gains, from the linearised loop at hover.

The closed loop over one control period, plant state and controller memory together,
``z_{k+1} = F(z_k)``, is linearised numerically at hover (central differences of the
compiled controller kernel and the compiled plant step, the same code the engine runs).
Its eigenvalues ``μ`` give continuous-time poles ``s = ln(μ) / T_c`` and each pole's
damping ratio ``ζ = −Re s / |s|``. The report shows the smallest ζ: a tuned gain set
that wins the objective with a lightly damped loop is flagged instead of celebrated.

A law that is not differentiable at hover (sign switching) has no linearisation: the
Jacobians at two step sizes disagree and the result says so instead of giving a number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..control.gains import Gains

__all__ = ["LOW_DAMPING", "Damping", "closed_loop_damping", "damping_text"]

LOW_DAMPING = 0.3
"""Damping ratio below which a gain set is flagged as lightly damped."""

_HOVER = (0.0, 8.0, 0.0)  # the helix's start point [m]: where the paper runs begin
_WARMUP = 300  # control periods at hover before linearising: filters and observers settle


@dataclass(frozen=True)
class Damping:
    """Damping of the linearised closed loop at hover.

    Attributes
    ----------
    zeta : float or None
        Smallest damping ratio over the closed-loop poles [-] (1 for real stable poles,
        negative for an unstable pole); None when there is no linearisation.
    wn : float or None
        Natural frequency of that pole [rad/s].
    poles : tuple of complex
        Continuous-time poles [1/s], memory constants and algebraic states left out.
    reason : str
        Why ``zeta`` is None (empty otherwise).
    """

    zeta: float | None
    wn: float | None
    poles: tuple[complex, ...] = ()
    reason: str = ""

    @property
    def low(self) -> bool:
        """Whether the loop is lightly damped (ζ below :data:`LOW_DAMPING`)."""
        return self.zeta is not None and self.zeta < LOW_DAMPING


def closed_loop_damping(controller: str, gains: Gains | None = None) -> Damping:
    """Linearise ``controller`` (with ``gains``) in closed loop at hover; return its damping.

    Parameters
    ----------
    controller : str
        Registered controller.
    gains : Gains or None
        Gains to linearise (default: the controller's defaults).

    Returns
    -------
    Damping
        The smallest damping ratio and its pole, or a reason when the law cannot be
        linearised (not differentiable at hover, or a law whose loop rebuilt here does not
        reproduce its engine run).
    """
    from ..control.contract import NMEM, NWORK
    from ..layout import NAUX, NS, NX
    from ..sim import prepare
    from ..sim.stepper import step_lanes
    from ..trajectories import Hover

    kw = {"gains": gains} if gains is not None else {}
    # the design model (paper plant, ideal actuators): the loop the gains were chosen for
    setup = prepare(controller, "paper-nominal", duration=1.0, plant="paper",
                    actuators="ideal", trajectory=Hover(x=_HOVER[0], y=_HOVER[1], z=_HOVER[2]),
                    **kw)
    tc = setup.dt * setup.ctrl_every
    ref = np.ascontiguousarray(setup.reference(np.zeros(1))[0])
    law = setup.spec.law
    u = np.zeros(4)
    aux = np.zeros(NAUX)
    work = np.zeros(NWORK)
    s2 = np.zeros((1, NS))
    u2 = np.zeros((1, 4))
    trig2 = np.zeros((1, 6))  # each call starts at step 0, where the RK4 recomputes it
    scale2 = setup.dist_scale.reshape(1, -1).copy()
    flags = np.zeros(1, dtype=np.int64)
    nx = NX

    def step(x: np.ndarray, mem: np.ndarray, first: bool = False) -> np.ndarray:
        """One control period from (x, mem): returns the next [x, mem]."""
        s2[0, :] = 0.0
        s2[0, :NX] = x
        m2 = mem.copy()
        law(0.0, x.copy(), ref, setup.gains, setup.p_ctrl, m2, tc, u, aux, work)
        u2[0] = u
        step_lanes(setup.plant, setup.physical, setup.p_plant, setup.eff, s2, trig2, u2,
                   setup.dprog, setup.dtable, 0, scale2, setup.dt, setup.ctrl_every, False,
                   first, flags)
        return np.concatenate([s2[0, :NX], m2])

    z = np.concatenate([setup.x0, np.zeros(NMEM)])
    # the loop built here must be the engine's: compare the first input with a real run
    from ..sim import run_setup

    first_u = run_setup(replace(setup, n_steps=2), log_every=1).u[0]
    step(z[:nx], z[nx:], True)
    if not np.allclose(u, first_u, rtol=1e-9, atol=1e-12):
        return Damping(None, None, (), "the law called on its own does not reproduce this "
                       "controller's engine run")
    for k in range(_WARMUP):
        z = step(z[:nx], z[nx:], k == 0)
    z0 = z
    n = z0.size

    def f(z: np.ndarray) -> np.ndarray:
        return step(z[:nx], z[nx:])

    def jacobian(eps: float) -> np.ndarray:
        jac = np.zeros((n, n))
        for j in range(n):
            h = eps * max(1.0, abs(z0[j]))
            zp, zm = z0.copy(), z0.copy()
            zp[j] += h
            zm[j] -= h
            jac[:, j] = (f(zp) - f(zm)) / (2.0 * h)
        return jac

    jac = jacobian(1e-6)
    coarse = jacobian(1e-5)
    if not (np.all(np.isfinite(jac)) and np.all(np.isfinite(coarse))):
        return Damping(None, None, (), "the linearisation is not finite")
    scale = max(float(np.abs(jac).max()), 1e-30)
    if float(np.abs(jac - coarse).max()) > 1e-3 * scale:
        return Damping(None, None, (), "not differentiable at hover (switching law): "
                       "no linearisation")
    # a memory slot that keeps its value whatever the state (a constant, a flag, an
    # unused slot) is a parameter, not a state: its row is the identity row
    eye = np.eye(n)
    keep = [j for j in range(n)
            if j < nx or not np.allclose(jac[j], eye[j], rtol=0.0, atol=1e-7)]
    mu = np.linalg.eigvals(jac[np.ix_(keep, keep)])
    mu = mu[np.abs(mu) > 1e-9]  # algebraic states (e.g. last input): no dynamics
    poles = np.log(mu.astype(complex)) / tc
    wn = np.abs(poles)
    if poles.size == 0:
        return Damping(None, None, (), "no closed-loop poles")
    zeta = np.where(wn > 0, -poles.real / np.where(wn > 0, wn, 1.0), 1.0)
    i = int(np.argmin(zeta))
    order = np.argsort(wn)
    return Damping(float(zeta[i]), float(wn[i]), tuple(complex(p) for p in poles[order]), "")


def damping_text(d: Damping | None) -> str:
    """Short text of a :class:`Damping` for tables: ``ζ = 0.58 at 7.6 rad/s``."""
    if d is None:
        return "–"
    if d.zeta is None:
        return d.reason
    if not math.isfinite(d.zeta):
        return "–"
    return f"ζ = {d.zeta:.3g} at {d.wn:.3g} rad/s"
