"""Exception types raised for a user's mistake.

Every error a user can cause derives from :class:`QuadbenchError`, itself a
``ValueError``, so callers can catch one type and the CLI can turn it into a
one-line message with exit status 2.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from typing import Any

__all__ = ["InvalidParameterError", "OutputError", "QUOTE_LIMIT", "QuadbenchError", "first_line",
           "ResourceError", "UnknownNameError", "printable", "quote", "shorten", "suggest"]

QUOTE_LIMIT = 200
"""Most characters of a bad value that an error message quotes."""


def first_line(exc: BaseException) -> str:
    """Return the first informative line of an exception's message (at most 200 characters).

    Numba's compile errors start with context lines ("Failed in ...", "During: ..."); the
    line after them says what went wrong.
    """
    lines = [s.strip() for s in str(exc).splitlines() if s.strip()]
    text = next((s for s in lines if not s.startswith(("Failed in", "During:"))),
                type(exc).__name__)
    return text[:200]


def quote(value: Any, limit: int = QUOTE_LIMIT) -> str:
    """Return ``repr(value)`` cut to ``limit`` characters (a message quotes, never floods).

    Non-printable characters in it are escaped (:func:`printable`; a ``str``'s ``repr``
    already does that, another object's ``__repr__`` need not).

    A huge integer is not even converted in full (Python refuses ``repr`` of integers over
    4300 digits): it is shown by its digit count.
    """
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 600:
        return f"<an integer of about {int(value.bit_length() * 0.30103) + 1} digits>"
    try:
        text = printable(repr(value))  # an object's own __repr__ may hold control characters
    except Exception:  # a repr that fails must not hide the real error
        text = f"<{printable(type(value).__name__)}>"
    return text if len(text) <= limit else text[:limit] + f"... ({len(text)} characters)"


def printable(text: str) -> str:
    r"""Return ``text`` with every non-printable character escaped as ``repr`` writes it.

    For text from outside quadbench (a plugin's exception, a file path) that a message or a
    listing prints: an ANSI escape sequence shows as ``\x1b[31m``, a newline as ``\n``,
    so it can neither restyle the terminal nor break the one-line message.
    """
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def shorten(text: str, limit: int = 2 * QUOTE_LIMIT) -> str:
    """Return ``text`` cut to ``limit`` characters (for messages that embed other messages)."""
    return text if len(text) <= limit else text[:limit] + "..."


class QuadbenchError(ValueError):
    """Base class of every user-facing quadbench error."""


class InvalidParameterError(QuadbenchError):
    """A parameter, gain, option or state has an invalid value."""


def suggest(name: object, choices: Sequence[str], n: int = 2) -> list[str]:
    """Return the choices closest to a mistyped ``name`` (case ignored), best first.

    A choice that differs only in case is the only answer (``BSC`` → ``bsc``); otherwise
    ``difflib``'s close matches (similarity 0.6 or more), e.g. ``pdc`` → ``pd``, ``pid``.
    """
    text = str(name) if isinstance(name, str) else ""
    if not text or len(text) > 64:  # not a mistyped name (and difflib is quadratic)
        return []
    folded = {c.lower(): c for c in choices}
    if text.lower() in folded:  # only the case differs: that is the one meant
        return [folded[text.lower()]]
    return [folded[m] for m in difflib.get_close_matches(text.lower(), list(folded), n=n,
                                                         cutoff=0.6)]


class ResourceError(QuadbenchError):
    """The work asked for does not fit this machine's memory or disk, or a folder is busy."""


class OutputError(QuadbenchError):
    """An output cannot be written (disk full, read-only, permission); nothing partial is left."""


class UnknownNameError(QuadbenchError):
    """A controller, scenario, trajectory or preset name is not registered."""

    def __init__(self, kind: str, name: object, choices: list[str] | tuple[str, ...]) -> None:
        self.kind = kind
        self.name = name
        self.choices = tuple(choices)
        self.suggestions = tuple(suggest(name, self.choices))
        hint = (f" (did you mean {' / '.join(self.suggestions)}?)" if self.suggestions else "")
        super().__init__(f"unknown {kind} {quote(name)}{hint}; valid choices: "
                         f"{', '.join(self.choices)}")
