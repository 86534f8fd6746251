"""recovery_time means recovery (docs/model.md §8): null when the run never comes back.

Definitions checked here against the logged error, computed independently with NumPy:
``peak_after_onset`` is the largest ‖e_pos‖ at a control instant t ≥ onset;
``recovery_time`` is t_r − onset with t_r the first control instant from which ‖e_pos‖
stays inside the band (0.05 m) to the end; 0 if it never left the band; NaN if the run
collapsed or is outside the band at its end.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import quadbench as qb
from quadbench.layout import R_P, X_X, X_Y, X_Z

ONSET = 10.0
BAND = 0.05


def _error_norm(res):
    pos = res.x[:, [X_X, X_Y, X_Z]]
    return np.linalg.norm(res.ref[:, R_P:R_P + 3] - pos, axis=1)


def _by_hand(res):
    e = _error_norm(res)
    after = res.t >= ONSET
    peak = float(e[after].max())
    out = np.flatnonzero(after & (e > BAND))
    if out.size == 0:
        return peak, 0.0
    if out[-1] == len(e) - 1:
        return peak, math.nan
    return peak, float(res.t[out[-1] + 1] - ONSET)


def test_recovery_time_of_a_run_that_recovers_matches_the_log():
    res = qb.simulate("dobsc", "paper-ramp", disturbance_scale=0.05)  # observer: no offset
    peak, rec = _by_hand(res)
    assert 0 < rec < 10 and res.metrics["recovery_time"] == pytest.approx(rec, abs=1e-9)
    assert res.metrics["peak_after_onset"] == pytest.approx(peak, rel=1e-12)
    assert peak > BAND


def test_never_back_inside_the_band_has_no_recovery_time():
    # plain backstepping keeps the offset (F/m)/(1 + k1 k2) = 0.225 m per axis > 0.05 m
    res = qb.simulate("bsc", "paper-ramp", disturbance_scale=0.05)
    assert res.ok and math.isnan(_by_hand(res)[1])
    assert math.isnan(res.metrics["recovery_time"])
    assert res.metrics["peak_after_onset"] == pytest.approx(_by_hand(res)[0], rel=1e-12)


def test_collapsed_run_has_no_recovery_time():
    res = qb.simulate("pd", "paper-ramp", disturbance_scale=0.5)
    assert res.status is qb.ExitStatus.COLLAPSED
    assert math.isnan(res.metrics["recovery_time"])


def test_never_left_the_band_recovers_at_once():
    res = qb.simulate("dobsc", "paper-ramp", disturbance_scale=0.0)
    assert _by_hand(res)[1] == 0.0 and res.metrics["recovery_time"] == 0.0


def test_run_ending_before_the_onset_has_neither():
    res = qb.simulate("pd", "paper-ramp", duration=5.0)
    assert math.isnan(res.metrics["recovery_time"]) and math.isnan(
        res.metrics["peak_after_onset"])


def test_null_in_json_and_empty_in_csv(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "quadbench", "run", "-c", "bsc", "-s",
                           "paper-ramp", "--disturbance-scale", "0.05", "--json"],
                          capture_output=True, text=True, timeout=300, check=True)
    assert json.loads(proc.stdout)["metrics"]["recovery_time"] is None
    assert "NaN" not in proc.stdout

    from quadbench.report.html import metrics_csv

    res = qb.simulate("bsc", "paper-ramp", disturbance_scale=0.05, log_every=0)
    text = metrics_csv([{"controller": "bsc", "collapse_time": None, **res.metrics}])
    head, row = text.splitlines()
    values = dict(zip(head.split(","), row.split(","), strict=True))
    assert values["recovery_time"] == "" and values["collapse_time"] == ""
    assert "nan" not in text.lower()
    assert float(values["peak_after_onset"]) == pytest.approx(res.metrics["peak_after_onset"])
