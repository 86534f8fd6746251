"""Argument checks shared by the public functions and constructors.

Each check returns the value in the form the code uses (a Python float, int or a float64
array of the stated shape) or raises :class:`~quadbench.errors.InvalidParameterError`
naming the argument and quoting at most 200 characters of the bad value. Booleans and
strings are never numbers here; NumPy integers and floats are.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

import numpy as np

from .errors import InvalidParameterError, quote

__all__ = ["boolean", "check_fields", "integer", "nonneg", "positive", "real", "vector"]


def real(name: str, value: Any, *, finite: bool = True) -> float:
    """Return ``value`` as a float; refuse non-numbers (bools and strings included)."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.integer
                                                              | np.floating):
        raise InvalidParameterError(f"{name} must be a real number, got {quote(value)}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond float range
        raise InvalidParameterError(f"{name} must be finite, got {quote(value)}") from None
    if finite and not math.isfinite(v):
        raise InvalidParameterError(f"{name} must be finite, got {quote(value)}")
    return v


def positive(name: str, value: Any) -> float:
    """Return a finite float > 0."""
    v = real(name, value)
    if v <= 0.0:
        raise InvalidParameterError(f"{name} must be > 0, got {quote(value)}")
    return v


def nonneg(name: str, value: Any) -> float:
    """Return a finite float >= 0."""
    v = real(name, value)
    if v < 0.0:
        raise InvalidParameterError(f"{name} must be >= 0, got {quote(value)}")
    return v


def integer(name: str, value: Any, low: int | None = None, high: int | None = None) -> int:
    """Return an int in ``[low, high]`` (either bound optional); refuse bools and floats."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise InvalidParameterError(f"{name} must be an integer, got {quote(value)}")
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        lo = "" if low is None else f">= {low}"
        hi = "" if high is None else f"<= {high}"
        rng = " and ".join(x for x in (lo, hi) if x)
        raise InvalidParameterError(f"{name} must be an integer {rng}, got {quote(value)}")
    return v


def boolean(name: str, value: Any) -> bool:
    """Return a bool; refuse anything else (``0``, ``"yes"``)."""
    if not isinstance(value, bool | np.bool_):
        raise InvalidParameterError(f"{name} must be True or False, got {quote(value)}")
    return bool(value)


def vector(name: str, value: Any, n: int, *, finite: bool = True) -> np.ndarray:
    """Return a float64 array of shape ``(n,)``; refuse other shapes (no flattening).

    Parameters
    ----------
    name : str
        Argument name for messages.
    value : array_like
        A sequence or array of ``n`` real numbers.
    n : int
        Required length.
    finite : bool
        Also refuse NaN and infinities.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):  # ragged nesting
        raise InvalidParameterError(f"{name} must be {n} numbers, got {quote(value)}") from None
    if raw.dtype.kind not in "iuf" or raw.shape != (n,):
        shape = f"shape {raw.shape}" if raw.dtype.kind in "iuf" else f"dtype {raw.dtype}"
        raise InvalidParameterError(f"{name} must have shape ({n},) ({n} real numbers), got "
                                    f"{shape}: {quote(value)}")
    arr = raw.astype(float)
    if finite and not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} must be finite, got {quote(arr.tolist())}")
    return arr


def check_fields(obj: Any, nonneg: tuple[str, ...] = (), positive: tuple[str, ...] = ()) -> None:
    """Check and normalise a frozen dataclass's numeric fields from their annotations.

    ``float`` fields must be finite real numbers (stored as float), ``tuple[float, float,
    float]`` fields three of them (stored as a tuple of floats), ``int`` fields seeds
    (:func:`quadbench._jit.rng.check_seed`); names in ``nonneg`` must be >= 0 (every element),
    in ``positive`` > 0. Raises :class:`InvalidParameterError` naming ``Class.field``.
    """
    from ._jit.rng import check_seed  # numba-backed: imported only when a dataclass is built

    for f in fields(obj):
        if not f.init:
            continue
        label = f"{type(obj).__name__}.{f.name}"
        value = getattr(obj, f.name)
        kind = str(f.type)
        norm: Any
        if kind == "float":
            norm = real(label, value)
            vals = [norm]
        elif kind == "tuple[float, float, float]":
            arr = vector(label, value, 3)
            norm = tuple(float(v) for v in arr)
            vals = list(norm)
        elif kind == "int":
            norm = check_seed(value, label)
            vals = []
        else:
            continue
        if f.name in nonneg and min(vals, default=0.0) < 0.0:
            raise InvalidParameterError(f"{label} must be >= 0, got {quote(value)}")
        if f.name in positive and min(vals, default=1.0) <= 0.0:
            raise InvalidParameterError(f"{label} must be > 0, got {quote(value)}")
        object.__setattr__(obj, f.name, norm)
