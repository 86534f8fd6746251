"""Unmanaged array views for the compiled loop (no reference counting).

Numba counts references to every array with *atomic* increments and decrements. Each
array that enters an inlined function becomes a new alias, and Numba's pruning pass
cannot remove those pairs in a loop as large as the engine's (it stops at any other
decref in between). Profiling the ``bsc`` loop found about 40 such atomic pairs per
step: half the run time, and a cache line that batch threads fought over.

:func:`unmanaged` returns a view of the same memory with a null ``meminfo``; Numba's
``NRT_incref``/``NRT_decref`` return at once on a null pointer. The caller must keep the
owning array alive for as long as the view is used: function arguments are (the caller
holds them), and a local owner must be used again after the loop.

:func:`ld` and :func:`st` read and write one element without Numba's wraparound of a
negative index, for the loops over lanes that should become SIMD code (the engine's RK4
stages, mixer and metrics): with the wraparound each index is a select, LLVM cannot see
that lane ``l + 1`` follows lane ``l`` in memory, and its loop vectoriser gives up.

:func:`lane_view` is a strided view of one lane's slots of a structure-of-arrays buffer
with a *constant* null ``meminfo``: a law written for flat arrays then runs on a lane of
the buffer inside a loop over lanes, and every reference count of the view folds away at
compile time (an :func:`unmanaged` view's null is only known at run time, so its counts
stay in the loop as branches around atomics, and the loop cannot become SIMD code).
"""

from __future__ import annotations

from typing import Any

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, overload
from numba.np.arrayobj import populate_array

__all__ = ["ld", "lane_view", "st", "unmanaged"]


@intrinsic
def _unmanaged(typingctx: Any, arr: Any) -> Any:
    if not isinstance(arr, types.Array):
        return None

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        src = context.make_array(arr)(context, builder, value=args[0])
        dst = context.make_array(arr)(context, builder)
        cgutils.copy_struct(dst, src)
        dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
        return dst._getvalue()

    return arr(arr), codegen


def unmanaged(arr: Any) -> Any:
    """Return a view of ``arr`` that compiled code does not reference-count.

    In plain Python (``NUMBA_DISABLE_JIT=1``, or the engine's pure-Python twin used by
    the benchmark) there is nothing to avoid, and ``arr`` itself is returned.
    """
    return arr


@overload(unmanaged, inline="always")
def _unmanaged_overload(arr: Any) -> Any:
    if isinstance(arr, types.Array):
        def impl(arr: Any) -> Any:
            return _unmanaged(arr)  # type: ignore[call-arg]
        return impl
    return None


@intrinsic
def _lane_view(typingctx: Any, arr: Any, start: Any, n: Any, step: Any) -> Any:
    if not (isinstance(arr, types.Array) and arr.ndim == 1
            and all(isinstance(a, types.Integer) for a in (start, n, step))):
        return None
    view = types.Array(arr.dtype, 1, "A")

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        src = context.make_array(sig.args[0])(context, builder, args[0])
        dst = context.make_array(view)(context, builder)
        itemsize = context.get_constant(types.intp, context.get_abi_sizeof(
            context.get_data_type(arr.dtype)))
        start, n, step = (context.cast(builder, a, t, types.intp)
                          for a, t in zip(args[1:], sig.args[1:], strict=True))
        populate_array(dst, data=builder.gep(src.data, [start], inbounds=True),
                       shape=[n], strides=[builder.mul(step, itemsize)], itemsize=itemsize,
                       meminfo=None)
        return dst._getvalue()

    return view(arr, start, n, step), codegen


def lane_view(arr: Any, start: int, n: int, step: int) -> Any:
    """Return ``arr[start : start + n·step : step]``, a view with no reference counting.

    Compiled, the view's ``meminfo`` is a constant null (see the module's notes); the
    caller keeps ``arr`` alive while the view is used. ``start + (n − 1)·step`` must lie
    inside ``arr`` (not checked).
    """
    return arr[start:start + n * step:step]


@overload(lane_view, inline="always")
def _lane_view_overload(arr: Any, start: Any, n: Any, step: Any) -> Any:
    if isinstance(arr, types.Array):
        def impl(arr: Any, start: Any, n: Any, step: Any) -> Any:
            return _lane_view(arr, start, n, step)  # type: ignore[call-arg]
        return impl
    return None


@intrinsic
def _load(typingctx: Any, arr: Any, i: Any) -> Any:
    if not (isinstance(arr, types.Array) and isinstance(i, types.Integer)):
        return None

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        a = context.make_array(sig.args[0])(context, builder, args[0])
        return builder.load(builder.gep(a.data, [args[1]], inbounds=True))

    return arr.dtype(arr, i), codegen


@intrinsic
def _store(typingctx: Any, arr: Any, i: Any, v: Any) -> Any:
    if not (isinstance(arr, types.Array) and isinstance(i, types.Integer)):
        return None

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        a = context.make_array(sig.args[0])(context, builder, args[0])
        val = context.cast(builder, args[2], sig.args[2], sig.args[0].dtype)
        builder.store(val, builder.gep(a.data, [args[1]], inbounds=True))
        return context.get_dummy_value()

    return types.void(arr, i, v), codegen


def ld(arr: Any, i: int) -> Any:
    """Return ``arr[i]`` of a flat array, for ``0 <= i < arr.size`` only (not checked).

    Compiled, a plain load: no wraparound of a negative index, which turns the index into
    a select that hides from LLVM that consecutive lanes are consecutive in memory (the
    loop vectoriser then gives up).
    """
    return arr[i]


def st(arr: Any, i: int, v: float) -> None:
    """``arr[i] = v`` of a flat array, for ``0 <= i < arr.size`` only (see :func:`ld`)."""
    arr[i] = v


@overload(ld)
def _ld_overload(arr: Any, i: Any) -> Any:
    def impl(arr: Any, i: Any) -> Any:
        return _load(arr, i)  # type: ignore[call-arg]
    return impl


@overload(st)
def _st_overload(arr: Any, i: Any, v: Any) -> Any:
    def impl(arr: Any, i: Any, v: Any) -> Any:
        _store(arr, i, v)  # type: ignore[call-arg]
    return impl
