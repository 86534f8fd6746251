"""Quick start: simulate two controllers on the paper's ramp scenario and compare them.

Run: ``python examples/quickstart.py``
"""

from __future__ import annotations

import quadbench as qb


def main(duration: float | None = None) -> dict[str, float]:
    """Print and return the position RMSE [m] of bsc and pd on paper-ramp (scale 0.05)."""
    kw = {} if duration is None else {"duration": duration}
    out = {}
    for name in ("bsc", "pd"):
        res = qb.simulate(name, "paper-ramp", disturbance_scale=0.05, **kw)
        out[name] = res.metrics["rmse_pos"]
        print(f"{name:4s} {res.status:9s} rmse_pos = {res.metrics['rmse_pos']:.4f} m, "
              f"max error = {res.metrics['max_err_pos']:.4f} m")
    return out


if __name__ == "__main__":
    main()
