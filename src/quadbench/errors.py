"""Exception types raised for a user's mistake.

Every error a user can cause derives from :class:`QuadbenchError`, itself a
``ValueError``, so callers can catch one type and the CLI can turn it into a
one-line message with exit status 2.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence

__all__ = ["InvalidParameterError", "QuadbenchError", "UnknownNameError", "suggest"]


class QuadbenchError(ValueError):
    """Base class of every user-facing quadbench error."""


class InvalidParameterError(QuadbenchError):
    """A parameter, gain, option or state has an invalid value."""


def suggest(name: object, choices: Sequence[str], n: int = 2) -> list[str]:
    """Return the choices closest to a mistyped ``name`` (case ignored), best first.

    A choice that differs only in case is the only answer (``BSC`` → ``bsc``); otherwise
    ``difflib``'s close matches (similarity 0.6 or more), e.g. ``pdc`` → ``pd``, ``pid``.
    """
    text = str(name)
    folded = {c.lower(): c for c in choices}
    if text.lower() in folded:  # only the case differs: that is the one meant
        return [folded[text.lower()]]
    return [folded[m] for m in difflib.get_close_matches(text.lower(), list(folded), n=n,
                                                         cutoff=0.6)]


class UnknownNameError(QuadbenchError):
    """A controller, scenario, trajectory or preset name is not registered."""

    def __init__(self, kind: str, name: object, choices: list[str] | tuple[str, ...]) -> None:
        self.kind = kind
        self.name = name
        self.choices = tuple(choices)
        self.suggestions = tuple(suggest(name, self.choices))
        hint = (f" (did you mean {' / '.join(self.suggestions)}?)" if self.suggestions else "")
        super().__init__(f"unknown {kind} {name!r}{hint}; valid choices: "
                         f"{', '.join(self.choices)}")
