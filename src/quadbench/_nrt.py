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
"""

from __future__ import annotations

from typing import Any

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, overload

__all__ = ["unmanaged"]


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
