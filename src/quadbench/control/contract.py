"""The controller-law contract: what a compiled law receives and must write.

Every controller, built-in or plugin, is one ``numba.njit`` function with these
arguments, in this order (all arrays float64, C-contiguous, 1-D)::

    law(t, x, r, g, pm, mem, dtc, u, aux, work) -> None

=========  ===========  ==================================================================
argument   shape        meaning
=========  ===========  ==================================================================
``t``      scalar       time [s] of this control instant
``x``      (12,)        measured state, paper order: φ, φ̇, θ, θ̇, ψ, ψ̇ [rad, rad/s], z, ż,
                        x, ẋ, y, ẏ [m, m/s] (world frame, z up; :mod:`quadbench.layout`)
``r``      (NREF,)      reference row: position, velocity, acceleration, jerk, snap
                        (world frame) [m, m/s, m/s², m/s³, m/s⁴], ψd, ψ̇d, ψ̈d, then the
                        attitude-mode flag with φd, θd (``R_*`` slots of the layout)
``g``      (≥ n,)       the controller's gains, in the field order of its gains dataclass
                        (read them through :func:`quadbench.control.gains.slots`)
``pm``     (NP,)        the controller's model of the vehicle (``QuadParams.to_array``,
                        ``P_*`` slots of :mod:`quadbench.params`); may differ from the plant
``mem``    (NMEM,)      memory owned by the run, zero at its start (integrators, filters,
                        observers); slots below ``M_FREE`` belong to the shared cascade
``dtc``    scalar       control period [s]
``u``      (4,)         output: U1 [N], U2 [N], U3 [N], U4 [N·m] (docs/model.md §1)
``aux``    (NAUX,)      output, logged: φd, θd, ψd [rad] (``A_*`` slots), free slots
``work``   (NWORK,)     scratch space, not kept between calls
=========  ===========  ==================================================================

The engine calls the law once per control period and holds ``u`` (zero-order hold). A
law must not allocate arrays, must not keep state outside ``mem``, and must not raise:
a raised exception stops the run with an error naming the controller.

A controller may also have a *lane form*, for batches (:mod:`quadbench._core.lanepass`): the
same arguments, as strided views of one lane of a structure-of-arrays block (compiled
against :data:`LANE_SIGNATURE`), returning True where it performed exactly the law's
operations and False where the run must be redone by the law (from its memory as it
was). It must make no call that LLVM cannot vectorise (library functions, ``math.sqrt``:
use :func:`quadbench._jit.kmath.sqrt` and the ``*_ok`` functions of :mod:`quadbench._jit.kmath`),
take no branch it cannot turn into a select, and write no memory slot at or above the
``lane_mem`` it is registered with.
"""

from __future__ import annotations

from numba import types

from ..layout import NAUX, NREF, NU, NX
from ..params import NP
from .cascade import M_FREE, NMEM

__all__ = ["LANE_SIGNATURE", "LAW_ARGS", "LAW_SIGNATURE", "M_FREE", "NMEM", "NWORK",
           "law_arrays"]

NWORK = 64
"""Size of the scratch array handed to a law."""

LAW_ARGS = ("t", "x", "r", "g", "pm", "mem", "dtc", "u", "aux", "work")
"""Parameter names of a law, in order."""

_ARR = types.float64[::1]
LAW_SIGNATURE = types.void(types.float64, _ARR, _ARR, _ARR, _ARR, _ARR, types.float64, _ARR,
                           _ARR, _ARR)
"""The Numba signature every law is compiled against when it is registered."""

_VIEW = types.Array(types.float64, 1, "A")
LANE_SIGNATURE = types.boolean(types.float64, _VIEW, _VIEW, _VIEW, _VIEW, _VIEW, types.float64,
                               _VIEW, _VIEW, _VIEW)
"""The Numba signature a lane form is compiled against when it is registered."""


def law_arrays() -> dict[str, int]:
    """Return the fixed lengths of the law's array arguments (``g`` excluded)."""
    return {"x": NX, "r": NREF, "pm": NP, "mem": NMEM, "u": NU, "aux": NAUX, "work": NWORK}
