"""Exception types raised for a user's mistake.

Every error a user can cause derives from :class:`QuadbenchError`, itself a
``ValueError``, so callers can catch one type and the CLI can turn it into a
one-line message with exit status 2.
"""

from __future__ import annotations

__all__ = ["InvalidParameterError", "QuadbenchError", "UnknownNameError"]


class QuadbenchError(ValueError):
    """Base class of every user-facing quadbench error."""


class InvalidParameterError(QuadbenchError):
    """A parameter, gain, option or state has an invalid value."""


class UnknownNameError(QuadbenchError):
    """A controller, scenario, trajectory or preset name is not registered."""

    def __init__(self, kind: str, name: object, choices: list[str] | tuple[str, ...]) -> None:
        self.kind = kind
        self.name = name
        self.choices = tuple(choices)
        super().__init__(f"unknown {kind} {name!r}; valid choices: {', '.join(self.choices)}")
