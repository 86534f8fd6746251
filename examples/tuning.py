"""Fair tuning: the same objective and budget for two controllers, then compare.

Run: ``python examples/tuning.py`` (the study is kept in ``out/study.db``; rerunning
resumes it).
"""

from __future__ import annotations

from pathlib import Path

from quadbench.experiments.tune import TuneSpec, tune
from quadbench.files.gainsfile import GainsFile, save_gains
from quadbench.files.provenance import provenance


def main(out: str | Path = "examples-output/tuning", trials: int = 40,
         duration: float | None = None) -> dict[str, tuple[float, float]]:
    """Tune pd and bsc; return ``{controller: (default objective, tuned objective)}``."""
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    storage = f"sqlite:///{(folder / 'study.db').resolve()}"
    result = {}
    gains = GainsFile()
    for name in ("pd", "bsc"):
        spec = TuneSpec(name, trials=trials, duration=duration)
        r = tune(spec, storage)
        result[name] = (r.default_objective, r.best_objective)
        gains = gains.merged(GainsFile({name: r.best_gains}, {name: r.tuning_record(spec)},
                                       {name: provenance()}))
        print(f"{name:4s} objective {r.default_objective:.4g} -> {r.best_objective:.4g} "
              f"in {r.trials} trials")
    save_gains(folder / "gains.toml", gains)
    print(f"gains: {folder / 'gains.toml'} (quadbench run -c bsc -s paper-ramp --gains ...)")
    return result


if __name__ == "__main__":
    main()
