"""The safety check a plugin's law passes before it runs: it stays inside its arrays.

The engine hands a law raw views of its own buffers (:mod:`quadbench._core.lawcall`), and
compiled code does not check indices: a law that writes ``u[10]`` overwrites the next
lane's state, a larger index aborts the process. Before its first run, a plugin's law (and
its lane form) is therefore called on a short sequence of inputs — a helix and an
attitude-hold reference, states about them, its default gains and the default vehicle —

- the law as plain Python (``law.py_func``) on arrays of exactly the contract's sizes,
  where NumPy raises ``IndexError`` at any index outside them, however far;
- the law and the lane form compiled (the kernels the engine will call, through their
  addresses), on arrays surrounded by :data:`PAD` guard values on either side: a write
  near an array, from the law or any helper it calls, changes a guard value.

Both also compare the inputs the law may only read (``x``, ``r``, ``g``, ``pm``; in the
lane block the measurement, reference, model and gains rows, and the memory rows at and
above ``lane_mem``) before and after each call. Any of these is a :class:`LawCheckError`
naming the argument, the slot and the rule. Built-in laws are not checked (their tests
cover them); a plugin's is checked once per process and kernel.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from ..control.contract import NMEM, NWORK
from ..control.registry import PluginError
from ..layout import NAUX, NREF, NU, NX, X_DZ, X_PHI, X_THETA, X_X, X_Y, X_Z
from ..params import NP, QuadParams
from ..trajectories import AttitudeHold, Helix
from .interrupt import TimedOut, run_interruptibly
from .lanepass import lane_block_size, lane_rows

__all__ = ["PAD", "TIMEOUT", "LawCheckError", "check_lanes", "check_law"]

PAD = 256
"""Guard values on each side of every array of the compiled check [float64 slots]."""

TIMEOUT = 20.0
"""Seconds the check's calls may take [s]: a law that does not return by then is refused
(it would hang every run)."""

_GUARD_BITS = np.uint64(0x7FF4_0BAD_C0DE_0BAD)  # a signalling-NaN payload no law computes
_N_CALLS = 24  # calls per reference
_READ_ONLY = ("x", "r", "g", "pm")
_WRITABLE = "u, aux, mem (from M_FREE), work"


class LawCheckError(PluginError):
    """A plugin's law reads or writes outside its arrays, or writes an input."""


def _guard() -> float:
    return float(np.array([_GUARD_BITS], dtype=np.uint64).view(np.float64)[0])


def _inputs() -> Iterator[tuple[float, np.ndarray, np.ndarray]]:
    # (t, x, r): states about a helix and an attitude-hold reference, with small errors
    dtc = 0.001
    for traj in (Helix(), AttitudeHold(phi=0.1, theta=-0.05, z=1.0)):
        t = np.arange(_N_CALLS) * dtc
        rows = traj.sample(t)
        for k in range(_N_CALLS):
            x = np.zeros(NX)
            x[X_X], x[X_Y], x[X_Z] = rows[k, 0] + 0.05, rows[k, 1] - 0.03, rows[k, 2] + 0.02
            x[X_DZ] = 0.1
            x[X_PHI], x[X_THETA] = 0.02 * np.sin(k), -0.01 * np.cos(k)
            yield float(t[k]), x, rows[k].copy()


def _what(name: str, size: int, offset: int) -> str:
    if offset < 0:
        return f"{name}[{offset}] ({-offset} before the start of {name} ({size},))"
    return f"{name}[{offset}] ({offset - size + 1} past the end of {name} ({size},))"


def _fail(spec: Any, detail: str) -> LawCheckError:
    return LawCheckError(f"plugin {spec.origin}: controller {spec.name!r}: {detail}; a law "
                         f"may write only {_WRITABLE} and must stay inside its arrays "
                         "(docs: Write your own controller)")


def _defaults(spec: Any) -> tuple[np.ndarray, np.ndarray]:
    model = QuadParams.paper()
    g = np.ascontiguousarray(spec.prepare(spec.default_gains(), model), dtype=float)
    pm = model.to_array()
    return g, pm


def _python_calls(spec: Any, law: Callable[..., Any], call: Callable[..., Any]) -> None:
    # NumPy checks every index: an IndexError is a law outside its arrays. Other
    # exceptions are Python's semantics, not the compiled law's (1/0 is inf there).
    try:
        call(law)
    except LawCheckError:
        raise
    except IndexError as exc:
        raise _fail(spec, f"as Python it indexes outside its arrays ({exc})") from None
    except Exception:  # noqa: BLE001 - the compiled check below decides
        pass


def _timed(spec: Any, what: str, work: Callable[[], None]) -> None:
    # in a worker thread: Ctrl-C stays immediate, and a law in an endless loop is an error
    # rather than a hang (its thread is left behind)
    errors: list[BaseException] = []

    def run() -> None:
        try:
            work()
        except LawCheckError as exc:
            errors.append(exc)

    try:
        run_interruptibly([run], timeout=TIMEOUT)
    except TimedOut:
        raise _fail(spec, f"{what} did not return within {TIMEOUT:g} s on the check's "
                          "inputs (an endless loop?)") from None
    if errors:
        raise errors[0]


def check_law(spec: Any, address: int | None) -> None:
    """Check the law of plugin ``spec`` (see the module docstring).

    Parameters
    ----------
    spec : ControllerSpec
        The plugin controller.
    address : int or None
        Address of its compiled law kernel (``LAW_C_SIGNATURE``); None checks the Python
        function only (``NUMBA_DISABLE_JIT=1``).

    Raises
    ------
    LawCheckError
        Naming the argument and slot written outside, or the input written.
    """
    g0, pm0 = _defaults(spec)
    ng = g0.size
    py = getattr(spec.law, "py_func", spec.law)
    sizes = {"x": NX, "r": NREF, "g": ng, "pm": NP, "mem": NMEM, "u": NU, "aux": NAUX,
             "work": NWORK}

    def guarded() -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        # every array inside guard values; the views have the contract's lengths, so
        # Python indexing past them raises, and a compiled write past them hits a guard
        bufs = {k: np.full(n + 2 * PAD, _guard()) for k, n in sizes.items()}
        views = {k: b[PAD:PAD + sizes[k]] for k, b in bufs.items()}
        for k in ("mem", "u", "aux", "work"):
            views[k][:] = 0.0
        views["g"][:] = g0
        views["pm"][:] = pm0
        return bufs, views

    def kept(bufs: dict[str, np.ndarray], views: dict[str, np.ndarray], x: np.ndarray,
             r: np.ndarray, how: str) -> None:
        for k, b in bufs.items():
            _guards_kept(spec, k, sizes[k], b, how)
        _inputs_kept(spec, {"x": (x, views["x"]), "r": (r, views["r"]),
                            "g": (g0, views["g"]), "pm": (pm0, views["pm"])})

    def python(law: Callable[..., Any]) -> None:
        # compiled helpers the Python law calls write through raw pointers: the guards
        # keep that off the heap (an exact-size array would not) and see it
        bufs, v = guarded()
        for t, x, r in _inputs():
            v["x"][:] = x
            v["r"][:] = r
            law(t, v["x"], v["r"], v["g"], v["pm"], v["mem"], 0.001, v["u"], v["aux"],
                v["work"])
            kept(bufs, v, x, r, "a compiled helper it calls writes")

    _timed(spec, "as Python, the law", lambda: _python_calls(spec, py, python))
    if address is None:
        return
    bufs, views = guarded()
    P = ctypes.POINTER(ctypes.c_double)
    fn = ctypes.CFUNCTYPE(ctypes.c_int32, ctypes.c_double, P, P, P, ctypes.c_int64, P, P,
                          ctypes.c_double, P, P, P)(address)

    def ptr(k: str) -> Any:
        return views[k].ctypes.data_as(P)

    def compiled() -> None:
        for t, x, r in _inputs():
            views["x"][:] = x
            views["r"][:] = r
            fn(t, ptr("x"), ptr("r"), ptr("g"), ng, ptr("pm"), ptr("mem"), 0.001, ptr("u"),
               ptr("aux"), ptr("work"))
            kept(bufs, views, x, r, "compiled, it writes")

    _timed(spec, "compiled, the law", compiled)


def _guards_kept(spec: Any, name: str, size: int, buf: np.ndarray, how: str) -> None:
    bits = buf.view(np.uint64)
    bad = np.flatnonzero(np.concatenate((bits[:PAD], bits[PAD + size:])) != _GUARD_BITS)
    if bad.size:
        i = int(bad[0])
        offset = i - PAD if i < PAD else size + (i - PAD)
        raise _fail(spec, f"{how} {_what(name, size, offset)}")


def _inputs_kept(spec: Any, pairs: dict[str, tuple[np.ndarray, np.ndarray]]) -> None:
    for name, (before, after) in pairs.items():
        changed = np.flatnonzero(before.view(np.uint64) != after.view(np.uint64))
        if changed.size:
            raise _fail(spec, f"it writes its input {name}[{int(changed[0])}] (read-only: "
                              f"{', '.join(_READ_ONLY)})")


def check_lanes(spec: Any, address: int | None, lanes: int) -> None:
    """Check the lane form of plugin ``spec`` for ``lanes`` lanes (see the module docstring).

    ``address``: its compiled lane-pass kernel (``LANES_C_SIGNATURE``), or None for the
    Python form only. The rows the pass may write: U, AUX, WK, OK, SAVE and the memory
    rows below ``spec.lane_mem``.
    """
    g0, pm0 = _defaults(spec)
    ng = g0.size
    L = lanes
    XM, R, U, AUX, WK, OK, MEM, SAVE, PM, G = lane_rows(L)
    size = int(lane_block_size(L, ng))
    # read-only row ranges of the block: measurements, reference, memory at and above
    # lane_mem, model, gains
    ranges = {"x": (XM, XM + NX * L), "r": (R, R + NREF),
              f"mem[{spec.lane_mem}:]": (MEM + spec.lane_mem * L, MEM + NMEM * L),
              "pm": (PM, PM + NP * L), "g": (G, G + ng * L)}

    def fill(blk: np.ndarray, x: np.ndarray, r: np.ndarray) -> None:
        for i in range(NX):
            blk[XM + i * L:XM + (i + 1) * L] = x[i]
        blk[R:R + NREF] = r
        for i in range(NP):
            blk[PM + i * L:PM + (i + 1) * L] = pm0[i]
        for i in range(ng):
            blk[G + i * L:G + (i + 1) * L] = g0[i]

    def kept(before: np.ndarray, blk: np.ndarray) -> None:
        for name, (a, b) in ranges.items():
            changed = np.flatnonzero(before[a:b].view(np.uint64) != blk[a:b].view(np.uint64))
            if changed.size:
                raise _fail(spec, f"its lane form writes the read-only rows {name} of the "
                                  f"lane block (slot {a + int(changed[0])})")

    if address is None:
        return
    guard = _guard()
    buf = np.full(size + 2 * PAD, guard)
    blk = buf[PAD:PAD + size]
    blk[:] = 0.0
    P = ctypes.POINTER(ctypes.c_double)
    fn = ctypes.CFUNCTYPE(None, ctypes.c_double, P, ctypes.c_int64, ctypes.c_double)(address)
    def compiled() -> None:
        # memory starts at zero, as the engine's
        for t, x, r in _inputs():
            fill(blk, x, r)
            before = blk.copy()
            fn(t, blk.ctypes.data_as(P), ng, 0.001)
            _guards_kept(spec, "the lane block", size, buf, "compiled, its lane form writes")
            kept(before, blk)

    _timed(spec, "compiled, the lane form", compiled)
