"""Plain values for calls inside compiled code, so that a helper compiles once, not per constant.

Numba types a constant as a *literal* (``Literal[int](0)``, ``Literal[bool](True)``), and a
compiled function called with a literal argument is compiled for that literal: a helper
called with ``0`` at one site and a variable at another is compiled twice, each time with
the whole pipeline (typing, lowering, LLVM's optimisation of its module). Type inference
also resolves a call while a loop variable still has the type of its initial constant
(``c = 0``), and resolves it again once the loop's ``c += 1`` makes it an integer: two
compiles again. In the engine this came to about a quarter of its compile time (measured
with Numba's compile events, 2026-12-20).

:func:`plain` returns its argument unchanged with the literal's underlying type (int64,
boolean, float64). The value is still a constant to LLVM once the helper is inlined, so the
machine code is the same; only the number of Numba compiles drops.
"""

from __future__ import annotations

from typing import Any, TypeVar

from numba import types
from numba.extending import intrinsic, overload

__all__ = ["plain"]

T = TypeVar("T")


@intrinsic
def _plain(typingctx: Any, x: Any) -> Any:
    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        # a literal's value arrives as a constant of the underlying LLVM type already
        return args[0]

    return types.unliteral(x)(x), codegen


def plain(x: T) -> T:
    """Return ``x``; compiled, typed as a plain value rather than a literal (module doc)."""
    return x


@overload(plain, inline="always")
def _plain_overload(x: Any) -> Any:
    def impl(x: Any) -> Any:
        return _plain(x)  # type: ignore[call-arg]

    return impl
