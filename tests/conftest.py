import numpy as np
import pytest

import quadbench as qb
from quadbench.control.openloop import OpenLoopInput
from quadbench.trajectories import Hover


@pytest.fixture
def paper() -> qb.QuadParams:
    return qb.QuadParams.paper()


def open_loop(u, *, plant="paper", x0=None, duration=1.0, dt=1e-3, params=None, **kw):
    """Open-loop run with constant U, collapse checks disabled."""
    p = params or qb.QuadParams.paper()
    opts = dict(
        gains=OpenLoopInput(*map(float, u)), plant=plant, duration=duration, dt=dt,
        params=p, trajectory=Hover(), collapse_radius=1e12, collapse_tilt=1e6,
    )
    if x0 is not None:
        opts["x0"] = np.asarray(x0, dtype=float)
    opts.update(kw)
    return qb.simulate("open-loop", "hover", **opts)
