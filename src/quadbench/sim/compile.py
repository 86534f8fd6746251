"""The compiled kernels an experiment needs, compiled before its work starts."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

__all__ = ["compile_for", "kernel_tasks"]


def kernel_tasks(controllers: Iterable[str], plants: Iterable[int], lanes: int = 1
                 ) -> list[Any]:
    """Return the kernel tasks of runs of ``controllers`` on ``plants`` (engine codes).

    With ``lanes > 1`` (batches) also the lane passes of the controllers that have one.
    """
    from .._core.kernels import Task
    from ..control.registry import controller_spec

    names = tuple(dict.fromkeys(controllers))
    return [*(Task(plant=p, lanes=lanes) for p in dict.fromkeys(plants)),
            *(Task(controller=c) for c in names),
            *(Task(controller=c, lanes=lanes) for c in names
              if lanes > 1 and controller_spec(c).lane_law is not None)]


def compile_for(controllers: Iterable[str], plants: Iterable[int], lanes: int = 1,
                say: Callable[[str], None] | None = None) -> None:
    """Compile the kernels of :func:`kernel_tasks` not cached yet, in parallel processes.

    ``say`` receives one announcement with an estimate before compiling, and a line when
    done; nothing when every kernel is cached.
    """
    from .._core.kernels import ensure

    ensure(kernel_tasks(controllers, plants, lanes), say)
