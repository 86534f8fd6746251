"""Argument checks shared by the public functions and constructors.

Each check returns the value in the form the code uses (a Python float, int or a float64
array of the stated shape) or raises :class:`~quadbench.errors.InvalidParameterError`
naming the argument and quoting at most 200 characters of the bad value. Booleans and
strings are never numbers here; NumPy integers and floats are.
"""

from __future__ import annotations

import math
import re
from dataclasses import fields
from typing import Any

import numpy as np

from .errors import InvalidParameterError, QuadbenchError, quote

__all__ = ["INT64_MAX", "INT64_MIN", "NAME_RULE", "TEXT_LIMIT", "boolean", "check_fields",
           "integer", "name_problem", "nonneg", "positive", "real", "safe_name", "text",
           "vector"]

INT64_MIN = -(2**63)
INT64_MAX = 2**63 - 1
"""The range of every integer argument: the compiled code holds them in int64."""

_NAME = re.compile(r"[a-z][a-z0-9_-]{0,63}")
NAME_RULE = "1 to 64 lowercase letters, digits, '-' or '_', starting with a letter"
"""What a registry name (controller, scenario) may be, as error messages state it.

Names are keys of TOML tables (``[gains.NAME]``), items of comma- and colon-separated lists
(``--controllers a,b``, ``--scenarios NAME:SCALE``), parts of file names and text of
terminal tables: this alphabet is safe in all of them, and needs no quoting or escaping."""

TEXT_LIMIT = 200
"""Most characters of a one-line text from outside quadbench (a summary, a description)."""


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
    """Return an int in ``[low, high]``; refuse bools and floats.

    The range is always within int64 (:data:`INT64_MIN` .. :data:`INT64_MAX`): a bound not
    given is int64's, since every count reaches compiled code, where a larger one would
    overflow.
    """
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise InvalidParameterError(f"{name} must be an integer, got {quote(value)}")
    v = int(value)
    lo = INT64_MIN if low is None else max(low, INT64_MIN)
    hi = INT64_MAX if high is None else min(high, INT64_MAX)
    if not lo <= v <= hi:
        # the bounds the caller gave, and int64's where that is the one broken
        rng = " and ".join([f">= {lo}"] * (low is not None or v < lo)
                           + [f"<= {hi}"] * (high is not None or v > hi))
        raise InvalidParameterError(f"{name} must be an integer {rng}, got {quote(value)}")
    return v


def name_problem(label: str, value: Any) -> str | None:
    """Return why ``value`` is not a safe registry name (see :data:`NAME_RULE`), or None.

    The message quotes the value escaped (:func:`quadbench.errors.quote`), so a control
    character in it is never echoed raw; callers add their context (a plugin's file).
    """
    if isinstance(value, str) and _NAME.fullmatch(value):
        return None
    return f"{label} {quote(value, 80)} must be a short word: {NAME_RULE}"


def safe_name(label: str, value: Any, error: type[QuadbenchError] = InvalidParameterError
              ) -> str:
    """Return ``value`` if it is a safe registry name (:data:`NAME_RULE`), else raise ``error``."""
    problem = name_problem(label, value)
    if problem is not None:
        raise error(problem)
    return str(value)


def text(label: str, value: Any, limit: int = TEXT_LIMIT, *, empty: bool = True) -> str:
    """Return ``value`` if it is one line of printable text of at most ``limit`` characters.

    For text that quadbench prints but did not write (a plugin's summary, a gain's unit, a
    scenario's description): a ``str`` (not a number), no control characters (ANSI escapes,
    newlines, tabs) or other non-printable ones, not blank unless ``empty``.
    """
    if not isinstance(value, str):
        raise InvalidParameterError(f"{label} must be a string (one line of text), got "
                                    f"{type(value).__name__} {quote(value, 80)}")
    if not value.isprintable():
        raise InvalidParameterError(f"{label} {quote(value, 80)} must be one line of printable "
                                    "text (no newlines, tabs or control characters)")
    if len(value) > limit:
        raise InvalidParameterError(f"{label} must be at most {limit} characters, got "
                                    f"{len(value)}: {quote(value, 80)}")
    if not empty and not value.strip():
        raise InvalidParameterError(f"{label} must not be empty, got {quote(value)}")
    return value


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
