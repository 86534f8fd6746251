"""``quadbench list``: controllers, scenarios, trajectories, disturbances, presets."""

from __future__ import annotations

import argparse

__all__ = ["command"]


def command(ns: argparse.Namespace) -> int:
    """Print the registries as tables; return the exit status."""
    from rich.console import Console
    from rich.table import Table

    from ...control.registry import CONTROLLERS, controllers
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
        t.add_row(name, spec.summary, spec.origin)
    con.print(t)
    t = Table(title="scenarios")
    t.add_column("name")
    t.add_column("v")
    t.add_column("description")
    for name, scn in SCENARIOS.items():
        t.add_row(name, str(scn.version), scn.description)
    con.print(t)
    con.print("trajectories: " + ", ".join(TRAJECTORIES))
    from rich.markup import escape

    from ...disturbances import DISTURBANCES

    t = Table(title="disturbance types")
    t.add_column("name")
    t.add_column("description")
    for name, cls in DISTURBANCES.items():  # units in brackets are text, not rich markup
        t.add_row(name, escape((cls.__doc__ or "").strip().splitlines()[0].replace("``", "")))
    con.print(t)
    con.print("presets: " + ", ".join(PRESETS))
    return 0
