"""Base class for controller gains: frozen dataclasses with units and checked bounds."""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass, field, fields, replace
from typing import Any, Self

import numpy as np

from ..errors import InvalidParameterError

__all__ = ["Gains", "gain", "slots"]


def gain(default: float, unit: str, *, minimum: float = 0.0, strict: bool = True,
         tune: tuple[float, float] | None = None) -> Any:
    """Declare a gain field with its unit and lower bound (strict ``>`` by default).

    ``tune = (low, high)`` puts the gain in the tuner's search space (sampled on a log
    scale); gains without it keep their value when tuning.
    """
    if tune is not None and not 0.0 < tune[0] <= default <= tune[1]:
        raise ValueError(f"tune bounds {tune} must be positive and contain {default}")
    return field(default=default, metadata={"unit": unit, "min": minimum, "strict": strict,
                                            "tune": tune})


@dataclass(frozen=True)
class Gains:
    """Base of every controller's gains; subclasses declare fields with :func:`gain`."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            label = f"{type(self).__name__}.{f.name}"
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
                raise InvalidParameterError(f"{label} must be a real number, got {value!r}")
            if not math.isfinite(value):
                raise InvalidParameterError(f"{label} must be finite, got {value!r}")
            lo = f.metadata.get("min", -math.inf)
            if f.metadata.get("strict", False) and not value > lo:
                raise InvalidParameterError(f"{label} must be > {lo:g}, got {value!r}")
            if not f.metadata.get("strict", False) and not value >= lo:
                raise InvalidParameterError(f"{label} must be >= {lo:g}, got {value!r}")
            object.__setattr__(self, f.name, float(value))

    def to_array(self) -> np.ndarray:
        """Return the gains as a flat float64 array, in field order."""
        return np.array([getattr(self, f.name) for f in fields(self)], dtype=float)

    def as_dict(self) -> dict[str, float]:
        """Return ``{field: value}``."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def search_space(cls) -> dict[str, tuple[float, float]]:
        """Return ``{gain: (low, high)}`` of the tunable gains (log-uniform bounds)."""
        return {f.name: f.metadata["tune"] for f in fields(cls) if f.metadata.get("tune")}

    def bandwidths(self) -> tuple[float, float] | None:
        """Return (attitude, position) loop bandwidths [rad/s], or None if not defined.

        The tuner keeps the cascade sensible by requiring the attitude loop to be several
        times faster than the position loop; controllers without a cascade return None.
        """
        return None

    def with_values(self, **values: float) -> Self:
        """Return a copy with some gains replaced; unknown names are an error."""
        names = {f.name for f in fields(self)}
        for key in values:
            if key not in names:
                raise InvalidParameterError(
                    f"unknown gain {key!r} for {type(self).__name__}; "
                    f"valid: {', '.join(sorted(names))}"
                )
        return replace(self, **values)


def slots(gains_type: type[Gains]) -> Any:
    """Return the slot of every gain in the kernel's gains array, by name.

    A law reads ``g[G.k1_xy]`` with ``G = slots(MyGains)`` (a module-level constant, so
    the compiler folds it): the index follows the dataclass's field order, which no law
    then has to repeat.

    >>> from quadbench.control.bsc import BSCGains
    >>> slots(BSCGains).k1_xy
    6
    """
    names = [f.name for f in fields(gains_type)]
    return namedtuple(f"{gains_type.__name__}Slots", names)(*range(len(names)))
