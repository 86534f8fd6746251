"""Simulation setup and execution: registry names to engine arrays, single runs, batches.

:func:`prepare` turns a controller, a scenario and overrides into a :class:`RunSetup`
(validation first); :func:`simulate` runs one and returns a :class:`quadbench.SimResult`;
:func:`run_batch` runs many variations of one setup in compiled lane groups.
(``quadbench.simulate`` is this package, under the path the docs have always used.)
"""

from .run import engine_call, law_failure, run_batch, run_outcome, run_setup, simulate
from .setup import (
    ACTUATORS,
    IDEAL_TILT,
    MAX_STEPS,
    PLANTS,
    RunSetup,
    check_run,
    prepare,
    run_memory,
    tables_needed,
)

__all__ = ["ACTUATORS", "IDEAL_TILT", "MAX_STEPS", "PLANTS", "RunSetup", "check_run",
           "engine_call", "law_failure", "prepare", "run_batch", "run_memory", "run_outcome",
           "run_setup", "simulate", "tables_needed"]
