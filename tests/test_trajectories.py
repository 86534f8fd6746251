"""Trajectories: analytic derivatives against finite differences, minimum snap."""

import numpy as np
import pytest

from quadbench.layout import R_A, R_J, R_P, R_S, R_V
from quadbench.trajectories import Circle, Helix, Lemniscate, Waypoints, trajectory


@pytest.mark.parametrize("traj", [Helix(), Circle(), Lemniscate(),
                                  Waypoints(points=((0, 0, 0), (1, 2, 1), (3, 1, 2)),
                                            times=(0.0, 3.0, 7.0))])
def test_derivatives_match_finite_differences(traj):
    t = np.linspace(0.5, 6.5, 2001)
    h = t[1] - t[0]
    rows = traj.sample(t)
    for lo, hi in ((R_P, R_V), (R_V, R_A), (R_A, R_J), (R_J, R_S)):
        fd = np.gradient(rows[:, lo:lo + 3], h, axis=0)[2:-2]
        scale = max(np.max(np.abs(rows[:, hi:hi + 3])), 1e-3)
        assert np.max(np.abs(fd - rows[2:-2, hi:hi + 3])) < 1e-3 * scale


def test_helix_is_the_papers():
    t = np.array([0.0, 10.0])
    rows = Helix().sample(t)
    assert np.allclose(rows[:, R_P:R_P + 3], [[0, 8, 0], [8 * np.sin(1), 8 * np.cos(1), 2]])


def test_minimum_snap_passes_waypoints_and_is_optimal():
    pts = ((0, 0, 0), (2, 0, 1), (2, 2, 2), (0, 2, 1))
    times = (0.0, 2.0, 5.0, 7.0)
    w = Waypoints(points=pts, times=times)
    rows = w.sample(np.array(times))
    assert np.allclose(rows[:, R_P:R_P + 3], pts, atol=1e-9)
    assert np.allclose(rows[[0, -1], R_V:R_J + 3], 0.0, atol=1e-9)  # at rest at both ends
    # perturbing the coefficients along any direction that keeps every constraint
    # (waypoints, end conditions, C^3 continuity) can only raise the snap cost
    base = w.snap_cost()
    rng = np.random.default_rng(0)
    for _ in range(3):
        pert = Waypoints(points=pts, times=times)
        null = _constraint_null_space(pert)
        c = pert.coeffs.copy().reshape(-1, 3)
        c += (null @ rng.normal(size=(null.shape[1], 3))) * 1e-2
        object.__setattr__(pert, "coeffs", c.reshape(pert.coeffs.shape))
        assert pert.snap_cost() > base


def _constraint_null_space(w):
    from quadbench.trajectories import _deriv_row
    ts = np.diff(np.asarray(w.times, float))
    nseg, ncoef = len(ts), 8
    rows = []
    def row(seg, vec):
        r = np.zeros(nseg * ncoef)
        r[seg * ncoef:(seg + 1) * ncoef] = vec
        return r
    for o in range(4):
        rows.append(row(0, _deriv_row(0.0, o)))
        rows.append(row(nseg - 1, _deriv_row(ts[-1], o)))
    for j in range(1, nseg):
        rows.append(row(j - 1, _deriv_row(ts[j - 1], 0)))
        rows.append(row(j, _deriv_row(0.0, 0)))
        for o in range(1, 4):
            rows.append(row(j - 1, _deriv_row(ts[j - 1], o)) - row(j, _deriv_row(0.0, o)))
    a = np.array(rows)
    _, s, vt = np.linalg.svd(a)
    return vt[len(s[s > 1e-9]):].T


def test_unknown_trajectory_lists_choices():
    with pytest.raises(ValueError, match="valid choices: .*helix"):
        trajectory("spiral")
