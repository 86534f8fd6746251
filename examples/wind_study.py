"""Wind study: position error against Dryden turbulence intensity, for three controllers.

Run: ``python examples/wind_study.py``
"""

from __future__ import annotations

from dataclasses import replace

import quadbench as qb
from quadbench.disturbances import DrydenWind
from quadbench.scenarios import scenario


def main(sigmas: tuple[float, ...] = (0.0, 0.5, 1.0, 2.0), duration: float = 30.0,
         seeds: int = 3) -> dict[str, list[float]]:
    """Mean position RMSE [m] over ``seeds`` gust realisations per turbulence σ [m/s]."""
    base = scenario("lemniscate-dryden")
    out: dict[str, list[float]] = {}
    for name in ("dobsc", "bsc", "pd"):
        row = []
        for sigma in sigmas:
            rmse = []
            for seed in range(seeds):
                wind = DrydenWind(mean=(2.0, 0.0, 0.0), sigma=(sigma,) * 3, seed=seed)
                scn = replace(base, disturbances=(wind,), duration=duration)
                rmse.append(qb.simulate(name, scn, log_every=0).metrics["rmse_pos"])
            row.append(sum(rmse) / len(rmse))
        out[name] = row
        print(f"{name:6s} " + "  ".join(f"σ={s:g}: {v:.4f} m" for s, v in zip(sigmas, row,
                                                                             strict=True)))
    return out


if __name__ == "__main__":
    main()
