"""Sweep statistics count evidence correctly (issue 13).

A deterministic cell (no offset, no noise) gives the same run for every seed: one outcome,
no interval. A cell with seeded initial offsets has as many outcomes as seeds, and its
intervals are computed from exactly its own runs (never pooled across grid values).
"""

import json
import math
from html.parser import HTMLParser

import numpy as np
import pytest

from quadbench.experiments.summary import (
    breaking_distribution,
    cells,
    load_rows,
    mean_ci,
    summarize,
    wilson,
)
from quadbench.experiments.sweep import parse_sweep, run_sweep
from quadbench.report.sweep_html import write_sweep_summary

SEEDS = 5


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    spec = parse_sweep({
        "name": "stats", "controllers": ["pd"], "scenarios": ["paper-ramp"], "seeds": SEEDS,
        "duration": 14.0, "grid": {"disturbance_scale": [0.05, 0.11],
                                   "initial_offset": [0.0, 1.0]},
    })
    run_sweep(spec, out)
    return out, load_rows(out)


def _cell(cell_list, scale, offset):
    (c,) = [c for c in cell_list
            if c["disturbance_scale"] == scale and c["initial_offset"] == offset]
    return c


def _rows_of(rows, scale, offset):
    return [r for r in rows if r["disturbance_scale"] == scale and r["initial_offset"] == offset]


def test_deterministic_cell_is_one_outcome(sweep):
    _, rows = sweep
    mine = _rows_of(rows, 0.05, 0.0)
    assert len(mine) == SEEDS
    assert len({json.dumps({k: v for k, v in r.items() if k not in ("run_id", "seed")},
                           sort_keys=True) for r in mine}) == 1  # really bit-identical
    c = _cell(cells(rows), 0.05, 0.0)
    assert c["replicates"] == SEEDS and c["outcomes"] == 1
    assert c["varies"] == []
    assert c["success_low"] is None and c["rmse_pos_low"] is None
    assert c["rmse_pos_mean"] == mine[0]["rmse_pos"]


def test_seeded_offsets_give_an_interval_over_five_distinct_outcomes(sweep):
    _, rows = sweep
    for scale in (0.05, 0.11):
        mine = _rows_of(rows, scale, 1.0)
        c = _cell(cells(rows), scale, 1.0)
        assert c["outcomes"] == SEEDS and c["varies"] == ["initial offset direction"]
        ok = [r for r in mine if r["status"] == "ok"]
        assert (c["success_low"], c["success_high"]) == wilson(len(ok), SEEDS)
        if len(ok) >= 2:
            m, lo, hi = mean_ci(np.array([r["rmse_pos"] for r in ok]))
            assert (c["rmse_pos_mean"], c["rmse_pos_low"], c["rmse_pos_high"]) == pytest.approx(
                (m, lo, hi), rel=1e-12)
    # the two scales are two cells with their own statistics, not one pooled sample
    a, b = _cell(cells(rows), 0.05, 1.0), _cell(cells(rows), 0.11, 1.0)
    assert a["rmse_pos_mean"] != b["rmse_pos_mean"]


def test_intervals_never_span_two_grid_values(sweep):
    _, rows = sweep
    summ = summarize(rows)
    assert summ["pd"]["runs"] == len(rows) and summ["pd"]["outcomes"] == 2 * 1 + 2 * SEEDS
    for c in summ["pd"]["cells"]:
        mine = _rows_of(rows, c["disturbance_scale"], c["initial_offset"])
        assert c["replicates"] == len(mine) == SEEDS
        ok = sorted({r["rmse_pos"] for r in mine if r["status"] == "ok"})
        if c["rmse_pos_low"] is not None:
            # the interval is the t interval of this cell's distinct values only
            m, lo, hi = mean_ci(np.array(ok))
            assert (c["rmse_pos_low"], c["rmse_pos_high"]) == pytest.approx((lo, hi))


def test_breaking_distribution_counts_identical_seeds_once(sweep):
    _, rows = sweep
    d = breaking_distribution(rows)["pd"]
    # offset 0: five identical seeds -> one value; offset 1 m: one per seed
    assert len(d) == 1 + SEEDS


class _Cells(HTMLParser):
    def __init__(self):
        super().__init__()
        self.rows, self._row, self._in = [], None, False

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self._in = dict(attrs).get("id") == "success"
        if tag == "tr" and self._in:
            self._row = []
        if tag == "td" and self._row is not None:
            self._row.append("")

    def handle_data(self, data):
        if self._row:
            self._row[-1] += data

    def handle_endtag(self, tag):
        if tag == "tr" and self._row:
            self.rows.append(self._row)
            self._row = None
        if tag == "table":
            self._in = False


def test_summary_html_reports_outcomes_and_what_varies(sweep):
    out, rows = sweep
    path = write_sweep_summary(rows, out / "_summary.html")
    p = _Cells()
    text = path.read_text()
    p.feed(text)
    assert len(p.rows) == 4  # one row per cell
    by_cell = {(float(r[1]), float(r[2])): r for r in p.rows}
    det = by_cell[(0.05, 0.0)]
    assert det[3:6] == [str(SEEDS), "1", "nothing (deterministic)"]
    assert det[7] == "one outcome: no interval"
    off = by_cell[(0.05, 1.0)]
    assert off[3:6] == [str(SEEDS), str(SEEDS), "initial offset direction"]
    assert off[7].startswith("[")
    assert "dataset (_sweep.json)" in text and "git_commit" in text
    meta = json.loads((out / "_sweep.json").read_text())
    assert set(meta["provenance"]) >= {"quadbench", "git_commit", "date", "python", "numpy",
                                       "numba", "platform", "command"}
    assert math.isfinite(float(off[8]))
