"""The lane pass: one control law evaluated for all lanes of a group as one SIMD loop.

A batch simulates lane groups of ``L`` runs of the same controller (see
:mod:`quadbench._core.engine`). Called lane by lane through its address, a law costs the same
per lane as in a single run. A law with a *lane form* (``ControllerSpec.lane_law``, e.g.
:func:`quadbench.control.bsc.bsc_lane`) is instead evaluated once per group by
:func:`lane_pass`: a loop over the lanes whose body is the law, reading and writing the
lanes' slots of one structure-of-arrays block through :func:`quadbench._jit.nrt.lane_view`,
which LLVM turns into SIMD code (8 lanes per instruction with AVX-512).

A lane form is the law itself with its rare paths left out (library calls, the first
call's start of a filter, the float modulo of an angle wrap, the attitude-mode branch):
it returns False for a lane where one of them was needed. Such a lane's memory is put
back as it was before the pass, and the engine evaluates the lane again with the law
(through its address). Where the lane form returns True it has performed exactly the
law's operations, so its results equal the law's bit for bit: a batch row still equals
the single run.

The block (offsets from its start, each row ``L`` wide, slot ``i`` of lane ``l`` at
``row_i + l``): measured state (NX rows), the reference row (NREF values, shared), the
command (NU rows), the logged auxiliaries (NAUX rows), scratch (NWORK rows), a flag row
(1.0 where the lane form held), the memory (NMEM rows), its copy from before the pass,
the controller model (NP rows) and the gains (``ng`` rows, last: their number depends on
the controller).
"""

from __future__ import annotations

from numba import njit

from .._jit.nrt import lane_view, ld, st
from ..control.contract import NMEM, NWORK
from ..layout import NAUX, NREF, NU, NX
from ..params import NP

__all__ = ["lane_block_size", "lane_pass", "lane_rows"]


@njit(cache=True, forceinline=True, error_model="numpy")
def lane_rows(L):
    """Offsets in a lane block of width ``L``: XM, R, U, AUX, WK, OK, MEM, SAVE, PM, G."""
    XM = 0
    R = XM + NX * L
    U = R + NREF
    AUX = U + NU * L
    WK = AUX + NAUX * L
    OK = WK + NWORK * L
    MEM = OK + L
    SAVE = MEM + NMEM * L
    PM = SAVE + NMEM * L
    G = PM + NP * L
    return XM, R, U, AUX, WK, OK, MEM, SAVE, PM, G


@njit(cache=True, forceinline=True, error_model="numpy")
def lane_block_size(L, ng):
    """Length of a lane block of width ``L`` for ``ng`` gains [float64 values]."""
    XM, R, U, AUX, WK, OK, MEM, SAVE, PM, G = lane_rows(L)
    return G + ng * L


# not cached on disk by Numba: its specialisations take a compiled function (the lane form)
# as an argument, and Numba's cache index of such keys breaks when two processes share it
# (pickling a key loaded from the other process raised "underlying object has vanished").
# The lanes kernels that inline it are cached whole (quadbench._core.kernels).
@njit(forceinline=True, error_model="numpy")
def lane_pass(law, t, b, L, ng, dtc, nmem):
    """Evaluate the lane form ``law`` for every lane of the block ``b``.

    Parameters
    ----------
    law : compiled function
        A lane form: the law's signature (see :mod:`quadbench.control.contract`),
        returning True where it held.
    t : float
        Time [s].
    b : ndarray (lane_block_size(L, ng),)
        The block (see the module's notes); its XM, R, MEM, PM and G rows are inputs.
    L, ng : int
        Lanes (a compile-time constant: the loop is SIMD code) and gains per lane.
    dtc : float
        Control period [s].
    nmem : int
        Memory slots ``0 .. nmem − 1`` that the lane form may write; a lane where it did
        not hold gets them back as they were.
    """
    XM, R, U, AUX, WK, OK, MEM, SAVE, PM, G = lane_rows(L)
    for j in range(nmem * L):
        st(b, SAVE + j, ld(b, MEM + j))
    for l in range(L):
        ok = law(t, lane_view(b, XM + l, NX, L), lane_view(b, R, NREF, 1),
                 lane_view(b, G + l, ng, L), lane_view(b, PM + l, NP, L),
                 lane_view(b, MEM + l, NMEM, L), dtc, lane_view(b, U + l, NU, L),
                 lane_view(b, AUX + l, NAUX, L), lane_view(b, WK + l, NWORK, L))
        st(b, OK + l, 1.0 if ok else 0.0)
    for l in range(L):
        if b[OK + l] == 0.0:
            for i in range(nmem):
                b[MEM + i * L + l] = b[SAVE + i * L + l]
