"""Typed simulation results."""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["ExitStatus", "SimResult"]


class ExitStatus(enum.StrEnum):
    """How a run ended.

    ``ok``; ``collapsed`` (tilt ≥ 90° or position error above the collapse radius after the
    grace time); ``diverged`` (a non-finite state).
    """

    OK = "ok"
    COLLAPSED = "collapsed"
    DIVERGED = "diverged"

    @property
    def failed(self) -> bool:
        """True for collapsed and diverged runs."""
        return self is not ExitStatus.OK


@dataclass(frozen=True)
class SimResult:
    """One simulated run.

    Attributes
    ----------
    controller, scenario : str
        Names of what ran.
    t : ndarray (n,)
        Logged control instants [s].
    x : ndarray (n, 12)
        True paper-order state at ``t`` (Euler angles also for the full plant).
    u : ndarray (n, 4)
        Commanded U [N, N, N, N·m].
    ref : ndarray (n, NREF)
        Reference rows at ``t`` (see :mod:`quadbench.layout`); evaluated on first access
        (the run itself does not log them).
    aux : ndarray (n, NAUX)
        Controller extras: attitude references φd, θd, ψd [rad], sliding surface, ...
    s : ndarray (n, 17) or (n, 12)
        Raw plant state: the full plant's p, v, q, ω, Ω; for the paper plant its state is
        ``x`` itself (the same array).
    metrics : dict
        docs/model.md §8 metrics (see :func:`quadbench.metrics.finalize`).
    status : ExitStatus
        How the run ended.
    collapse_time : float or None
        Time of collapse or divergence [s].
    config : dict
        What ran: plant, actuators, dt, duration, seed, gains, parameters.
    """

    controller: str
    scenario: str
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    _ref: np.ndarray | Callable[[], np.ndarray] = field(repr=False)
    aux: np.ndarray
    s: np.ndarray
    metrics: dict[str, float]
    status: ExitStatus
    collapse_time: float | None
    config: dict[str, Any] = field(default_factory=dict)

    @property
    def ref(self) -> np.ndarray:
        """Reference rows at ``t`` (n, NREF), evaluated once on first access."""
        rows = self._ref
        if callable(rows):
            rows = rows()
            object.__setattr__(self, "_ref", rows)
        return rows

    def to_pandas(self) -> Any:
        """Return the log as a pandas DataFrame (columns as in :mod:`quadbench.store.export`)."""
        from .store.export import to_pandas

        return to_pandas(self)

    def save(self, path: Any) -> Any:
        """Write the run to ``.csv``, ``.parquet``, ``.mat`` or ``.npz`` (by suffix)."""
        from .store.export import save

        return save(self, path)

    @property
    def ok(self) -> bool:
        """True when the run finished without collapse."""
        return self.status is ExitStatus.OK
