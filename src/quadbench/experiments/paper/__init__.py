"""The paper reproduction: scenarios, settings, breaking points and the paper's claims.

Both paper scenarios for every controller in two settings, breaking points with their
resolution, feasibility bounds, the literal 9 N ramp, and each claim of the paper checked
against the numbers. Every sentence of the claims table is computed from the results
(:func:`paper_claims`); a claim checked by reading the equations says "analytical".

The package has three parts: :mod:`.run` runs the experiments (:func:`run_paper`; the
report folder of ``quadbench paper`` is :func:`quadbench.workflows.write_paper`);
:mod:`.results` is the results model (:class:`PaperResults` and its parts);
:mod:`.claims` computes the claims and writes their sentences (:func:`paper_claims`);
:mod:`.readings` explains the numbers (which breaking scale a law's is, what a switching
law does under the ramp, the start-up transient).
:mod:`.export` writes the data files, ``metrics.csv`` and ``metrics.json``. Every name
is also importable from here.
"""

from .claims import (
    ThrustNeed,
    fmt,
    literal_thrust,
    measured_order,
    paired_order,
    paired_ratio,
    paper_claims,
    steady_order_claims,
)
from .export import metrics_csv, metrics_json, metrics_rows, write_metrics
from .readings import BreakingReading, breaking_reading, readings
from .results import (
    ALT_RADII,
    COLLAPSE_RADIUS,
    FIGURE_SET,
    INPUT_WINDOW,
    LITERAL_LOG_EVERY,
    LITERAL_SCALE,
    LOSS_RADIUS,
    PAPER_TRIO,
    RAMP_SCALE,
    RUN_LOG_EVERY,
    SCENARIOS,
    SETTINGS,
    ZOOM,
    Claim,
    FairRow,
    InputTrace,
    PaperResults,
    amplitude_spectrum,
    input_trace,
    noise_spec,
    real_tilt_deg,
    setting_tilt,
)
from .run import decimate, run_paper

__all__ = [
    "ALT_RADII", "COLLAPSE_RADIUS", "FIGURE_SET", "INPUT_WINDOW", "LITERAL_LOG_EVERY",
    "LITERAL_SCALE", "LOSS_RADIUS", "PAPER_TRIO", "RAMP_SCALE", "RUN_LOG_EVERY", "SCENARIOS",
    "SETTINGS", "ZOOM", "BreakingReading", "Claim", "FairRow", "InputTrace", "PaperResults",
    "ThrustNeed", "amplitude_spectrum", "breaking_reading", "decimate", "fmt", "input_trace",
    "literal_thrust", "measured_order", "metrics_csv", "metrics_json", "metrics_rows",
    "noise_spec", "paired_order", "paired_ratio", "paper_claims", "readings",
    "real_tilt_deg", "run_paper", "setting_tilt", "steady_order_claims", "write_metrics",
]
