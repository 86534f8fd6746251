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
"""

from __future__ import annotations

from typing import Any

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, overload

__all__ = ["ld", "st", "unmanaged"]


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
