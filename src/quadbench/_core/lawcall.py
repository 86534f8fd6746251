"""Calling a controller law through its address from the compiled engine.

Each law is compiled on its own into a C-callable kernel (see :mod:`quadbench._core.kernels`)
with the signature::

    int32 law_c(float64 t, float64* x, float64* r, float64* g, int64 ng, float64* pm,
                float64* mem, float64 dtc, float64* u, float64* aux, float64* work)

returning 0, or 1 when the law raised. The engine receives the kernel's address as an
integer and calls it with :func:`call_law`, so one compiled engine serves every
controller and a controller compiles (and is cached) without the engine. In plain
Python (``NUMBA_DISABLE_JIT=1``) the "address" is a key of :data:`PY_LAWS`, and the call
is an ordinary Python call.
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba import types
from numba.extending import intrinsic, overload

__all__ = ["PY_ERRORS", "PY_LANES", "PY_LAWS", "call_lanes", "call_law"]

PY_LAWS: dict[int, Any] = {}
"""Laws by key, for the plain-Python engine (``NUMBA_DISABLE_JIT=1``)."""

PY_ERRORS: list[BaseException] = []
"""The last exception a law raised in the plain-Python engine (for ``run --check``, which
names it; compiled code cannot carry it)."""


def call_law(law: int, t: float, x: Any, r: Any, g: Any, pm: Any, mem: Any, dtc: float, u: Any,
             aux: Any, work: Any) -> int:
    """Call the law ``law`` (an address, compiled; a :data:`PY_LAWS` key, plain Python).

    Returns 0, or 1 if the law raised an exception.
    """
    try:
        PY_LAWS[law](t, x, r, g, pm, mem, dtc, u, aux, work)
    except Exception as exc:  # the compiled wrapper reports a raising law the same way
        PY_ERRORS[:] = [exc]
        return 1
    return 0


@intrinsic
def _call_addr(typingctx: Any, addr: Any, t: Any, x: Any, r: Any, g: Any, pm: Any, mem: Any,
               dtc: Any, u: Any, aux: Any, work: Any) -> Any:
    sig = types.int32(addr, t, x, r, g, pm, mem, dtc, u, aux, work)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        dbl = ir.DoubleType()
        ptr = dbl.as_pointer()
        i64 = ir.IntType(64)
        fnty = ir.FunctionType(ir.IntType(32), [dbl, ptr, ptr, ptr, i64, ptr, ptr, dbl, ptr,
                                                ptr, ptr])

        def data(i: int) -> Any:
            return context.make_array(signature.args[i])(context, builder, args[i]).data

        def length(i: int) -> Any:
            arr = context.make_array(signature.args[i])(context, builder, args[i])
            return builder.extract_value(arr.shape, 0)

        fn = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(fn, [args[1], data(2), data(3), data(4), length(4), data(5),
                                 data(6), args[7], data(8), data(9), data(10)])

    return sig, codegen


@overload(call_law, inline="always")
def _call_law_overload(law: Any, t: Any, x: Any, r: Any, g: Any, pm: Any, mem: Any, dtc: Any,
                       u: Any, aux: Any, work: Any) -> Any:
    def impl(law: Any, t: Any, x: Any, r: Any, g: Any, pm: Any, mem: Any, dtc: Any, u: Any,
             aux: Any, work: Any) -> Any:
        return _call_addr(law, t, x, r, g, pm, mem, dtc, u, aux, work)  # type: ignore[call-arg]
    return impl


PY_LANES: dict[int, Any] = {}
"""Lane passes by key, for the plain-Python engine (see :func:`call_lanes`)."""


def call_lanes(lanes: int, t: float, b: Any, offset: int, ng: int, dtc: float) -> None:
    """Run the lane pass ``lanes`` (an address; a :data:`PY_LANES` key, plain Python).

    The pass (:func:`quadbench._core.lanepass.lane_pass`, compiled for one controller and the
    batch width) works on the lane block that starts at ``b[offset]``, with ``ng`` gains
    per lane. It cannot fail: a lane where the lane form did not hold is flagged in the
    block and left for the law.
    """
    PY_LANES[lanes](t, b[offset:], ng, dtc)


@intrinsic
def _call_lanes_addr(typingctx: Any, addr: Any, t: Any, b: Any, offset: Any, ng: Any,
                     dtc: Any) -> Any:
    sig = types.void(addr, t, b, offset, ng, dtc)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        dbl = ir.DoubleType()
        fnty = ir.FunctionType(ir.VoidType(), [dbl, dbl.as_pointer(), ir.IntType(64), dbl])
        data = context.make_array(signature.args[2])(context, builder, args[2]).data
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        offset = context.cast(builder, args[3], signature.args[3], types.int64)
        ng = context.cast(builder, args[4], signature.args[4], types.int64)
        t = context.cast(builder, args[1], signature.args[1], types.float64)
        dtc = context.cast(builder, args[5], signature.args[5], types.float64)
        builder.call(fn, [t, builder.gep(data, [offset], inbounds=True), ng, dtc])
        return context.get_dummy_value()

    return sig, codegen


@overload(call_lanes, inline="always")
def _call_lanes_overload(lanes: Any, t: Any, b: Any, offset: Any, ng: Any, dtc: Any) -> Any:
    def impl(lanes: Any, t: Any, b: Any, offset: Any, ng: Any, dtc: Any) -> Any:
        _call_lanes_addr(lanes, t, b, offset, ng, dtc)  # type: ignore[call-arg]
    return impl
