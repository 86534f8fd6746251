"""A Monte Carlo sweep: success rate over disturbance scale × model mass error.

Writes a resumable Parquet dataset and its ``_summary.html`` into ``out``; read the rows
back with ``quadbench.load_sweep(out)`` (or pandas, pyarrow, DuckDB).
Run: ``python examples/sweep.py``
"""

from __future__ import annotations

from pathlib import Path

from quadbench.experiments.summary import load_rows, summarize
from quadbench.experiments.sweep import parse_sweep, run_sweep
from quadbench.report.sweep_html import write_dataset_summary


def main(out: str | Path = "examples-output/sweep", seeds: int = 10,
         duration: float = 30.0) -> dict[str, float]:
    """Run the sweep and return each controller's success rate."""
    spec = parse_sweep({
        "name": "example", "controllers": ["bsc", "dobsc", "pd"], "scenarios": ["paper-ramp"],
        "seeds": seeds, "duration": duration,
        "grid": {"disturbance_scale": [0.0, 0.05, 0.1, 0.15], "mass_error": [-0.2, 0.0, 0.2],
                 "initial_offset": [0.2]},
    })
    folder = run_sweep(spec, out)
    rows = load_rows(folder)
    summary = write_dataset_summary(folder)
    rates = {c: s["success"] for c, s in summarize(rows).items()}
    for c, r in rates.items():
        print(f"{c:6s} success {r:.0%} of {len([x for x in rows if x['controller'] == c])} runs")
    print(f"summary: {summary}")
    return rates


if __name__ == "__main__":
    main()
