"""``quadbench list``: controllers, scenarios, trajectories, disturbances, presets."""

from __future__ import annotations

import argparse

__all__ = ["command"]


def command(ns: argparse.Namespace) -> int:
    """Print the registries as tables; return the exit status."""
    from rich.console import Console
    from rich.table import Table

    from ...control.registry import CONTROLLERS, controllers
    from ...disturbances import DISTURBANCES
    from ...params import PRESETS
    from ...scenarios import SCENARIOS
    from ...trajectories import TRAJECTORIES

    con = Console()
    t = Table(title="controllers")
    t.add_column("name")
    t.add_column("law")
    t.add_column("from")
    for name in controllers():  # plugins from the environment and packages included
        spec = CONTROLLERS[name]
        t.add_row(_cell(name), _cell(spec.summary), _cell(spec.origin))
    con.print(t)
    t = Table(title="scenarios")
    t.add_column("name")
    t.add_column("v")
    t.add_column("description")
    for name, scn in SCENARIOS.items():
        t.add_row(_cell(name), str(scn.version), _cell(scn.description))
    con.print(t)
    con.print(_cell("trajectories: " + ", ".join(TRAJECTORIES)))
    t = Table(title="disturbance types")
    t.add_column("name")
    t.add_column("description")
    for name, cls in DISTURBANCES.items():
        t.add_row(_cell(name),
                  _cell((cls.__doc__ or "").strip().splitlines()[0].replace("``", "")))
    con.print(t)
    con.print(_cell("presets: " + ", ".join(PRESETS)))
    return 0


def _cell(text: object) -> str:
    """Return ``text`` as rich prints it literally: markup escaped, control characters shown.

    Every cell is text from a registry, and plugins add to them: ``[m/s]`` or ``[/]`` in
    a summary is text, not markup, and an ANSI escape is shown, not obeyed.
    """
    from rich.markup import escape

    from ...errors import printable

    return escape(printable(str(text)))
