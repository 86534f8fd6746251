"""Issue 8: every example in ``examples/`` runs (small budgets) and gives sane numbers."""

import importlib.util
import math
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _load(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_example_is_covered():
    assert {p.stem for p in EXAMPLES.glob("*.py")} == {
        "quickstart", "custom_controller", "custom_trajectory", "wind_study", "sweep", "tuning"}


def test_quickstart():
    out = _load("quickstart").main(duration=15.0)
    assert out["bsc"] < out["pd"]  # feedforward and cancellation beat the plain PD cascade


def test_custom_controller():
    out = _load("custom_controller").main(duration=15.0)
    # the user's PD has acceleration feedforward, the built-in pd has none
    assert out["mine"] < out["pd"]


def test_custom_trajectory():
    out = _load("custom_trajectory").main()
    # feedforward of the minimum-snap derivatives: se3 tracks better than the plain PD
    assert out["se3"] < out["pd"] and all(math.isfinite(v) for v in out.values())


def test_wind_study():
    out = _load("wind_study").main(sigmas=(0.0, 4.0), duration=10.0, seeds=2)
    for name in ("pd", "bsc"):  # no disturbance observer: stronger turbulence, larger error
        assert out[name][1] > out[name][0]
    assert out["dobsc"][1] < out["pd"][1]


def test_sweep_example(tmp_path):
    from quadbench.experiments.summary import load_rows

    rates = _load("sweep").main(out=tmp_path / "s", seeds=2, duration=12.0)
    assert set(rates) == {"bsc", "dobsc", "pd"}
    rows = load_rows(tmp_path / "s")
    for c, rate in rates.items():  # the printed rate is the share of runs that flew
        mine = [r for r in rows if r["controller"] == c]
        assert len(mine) == 24 and rate == sum(r["status"] == "ok" for r in mine) / 24
    assert (tmp_path / "s" / "_summary.html").exists()


def test_tuning_example(tmp_path):
    from quadbench.experiments.tune import TuneSpec, evaluate
    from quadbench.files.gainsfile import load_gains

    out = _load("tuning").main(out=tmp_path / "t", trials=12, duration=10.0)
    saved = load_gains(tmp_path / "t" / "gains.toml")
    for name, (default, tuned) in out.items():
        # (tuned <= default holds by construction: the defaults are trial 0.) The gains
        # file holds the gains that scored the reported objective, and they differ from
        # the defaults whenever the study found better ones.
        spec = TuneSpec(name, trials=12, duration=10.0)
        assert evaluate(spec, saved.gains[name]) == tuned
        assert saved.tuning[name]["objective"] == tuned
        assert (saved.gains[name] != spec_defaults(name)) == (tuned < default)


def spec_defaults(name):
    from quadbench.control.registry import controller_spec

    return controller_spec(name).default_gains()


@pytest.mark.parametrize("name", ["quickstart", "custom_controller", "custom_trajectory",
                                  "wind_study", "sweep", "tuning"])
def test_examples_have_main_and_a_docstring(name):
    mod = _load(name)
    assert callable(mod.main) and mod.__doc__ and "Run:" in mod.__doc__
