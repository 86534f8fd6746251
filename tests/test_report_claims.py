"""The report shows breaking points with their resolution, the numeric collapse claims and
the literal 9 N ramp, and its verdicts follow the numbers (issue 13)."""

import json
from html.parser import HTMLParser

import pytest

from quadbench.experiments.paper import (
    ALT_RADII,
    LITERAL_SCALE,
    SETTINGS,
    fmt,
    real_tilt_deg,
    run_paper,
)
from quadbench.report.html import write_report


class _Tables(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tables: dict[str, list[list[str]]] = {}
        self._id = None
        self._row = None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self._id = dict(attrs).get("id")
            self.tables.setdefault(self._id, [])
        elif tag == "tr" and self._id:
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._row.append("")

    def handle_data(self, data):
        if self._row:
            self._row[-1] += data

    def handle_endtag(self, tag):
        if tag == "tr" and self._row is not None and self._id:
            self.tables[self._id].append(self._row)
            self._row = None
        elif tag == "table":
            self._id = None


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    res = run_paper(quick=True)
    write_report(res, out, [], formats=("png",))
    p = _Tables()
    p.feed((out / "report.html").read_text())
    return res, p.tables, json.loads((out / "metrics.json").read_text())


def test_claims_table_has_brackets_and_the_numeric_claims(report):
    res, tables, _ = report
    claims = {r[0]: r[1:] for r in tables["claims"][1:]}
    for setting in SETTINGS:
        measured, verdict, why = claims[
            f"Collapse order under the growing ramp SMC → PD → BSC ({setting} setting)"]
        for c in ("pd", "smc", "bsc-paper"):
            for r, b in res.by_radius(setting, c).items():
                assert f"{c} {fmt(b.scale, 4)} [{fmt(b.bracket[0], 4)}, " \
                       f"{fmt(b.bracket[1], 4)}]" in measured.split(f"{r:g} m: ")[1]
        # paired by radius: the verdict follows the brackets at each radius, recomputed here
        per = []
        for a, b in (("smc", "pd"), ("pd", "bsc-paper")):
            kinds = set()
            for r in res.by_radius(setting, a):
                (lo1, hi1), (lo2, hi2) = (res.by_radius(setting, a)[r].bracket,
                                          res.by_radius(setting, b)[r].bracket)
                kinds.add("before" if hi1 < lo2 else "after" if hi2 < lo1 else "open")
            per.append("holds" if kinds == {"before"} else
                       "does not hold" if kinds == {"after"} else "indistinguishable")
        want = ("does not hold" if "does not hold" in per else
                "holds" if per == ["holds", "holds"] else "indistinguishable")
        assert verdict == want
        assert measured.startswith("measured ")
        for text in ("PD collapsed after adding 133.33 % of the first disturbance force",
                     "BSC collapsed after adding about 50 % of the previous disturbance force"):
            m, v, w = claims[f"{text} ({setting} setting)"]
            assert v in ("holds", "does not hold", "indistinguishable")
            assert all(f"({r:g} m)" in m for r in (1.5, 2, 3))
    assert claims["BSC does not cancel system nonlinearities"][1] == "analytical"
    assert all("(0)" not in " ".join(v) for v in claims.values())
    assert all("exactly 0 < exactly 0" not in " ".join(v) for v in claims.values())


def test_breaking_table_shows_bracket_radii_and_range(report):
    res, tables, data = report
    head, *rows = tables["breaking"]
    assert head[3] == "bracket" and head[4:4 + len(ALT_RADII)] == [
        f"at {r:g} m" for r in ALT_RADII]
    assert len(rows) == len(res.breaking)
    for row in rows:
        b = res.breaking[(row[0], row[1])]
        assert row[3] == f"[{fmt(b.bracket[0], 4)}, {fmt(b.bracket[1], 4)}]"
        lo, hi = res.breaking_range(row[0], row[1])
        assert row[4 + len(ALT_RADII)] == f"{fmt(lo, 4)}–{fmt(hi, 4)}"
    for bp in data["breaking_points"]:
        assert bp["bracket"][0] < bp["scale"] <= bp["bracket"][1] + 1e-15
        assert bp["range"][0] <= bp["bracket"][0] and bp["range"][1] >= bp["bracket"][1]
        assert {a["collapse_radius"] for a in bp["alternative_radii"]} == set(ALT_RADII)


def test_literal_ramp_collapse_times_for_every_controller(report):
    res, tables, data = report
    # one row per controller, the settings side by side (issue 15: narrow, next to the figure)
    head, rows = tables["literal"][:2], tables["literal"][2:]
    assert head[0] == ["controller"] + [f"{s} setting" for s in SETTINGS]
    assert [r[0] for r in rows] == list(res.controllers)
    for r in rows:
        for j, s in enumerate(SETTINGS):
            run = res.literal[(s, r[0])]
            when, after, tilt = r[1 + 3 * j:4 + 3 * j]
            assert run.config["disturbance_scale"] == LITERAL_SCALE
            assert str(run.status) == "collapsed"
            assert when == fmt(run.collapse_time, 5)
            assert after == fmt(run.collapse_time - 10.0, 3)
            assert tilt == fmt(float(real_tilt_deg(run).max()), 3)
            assert 10.0 < run.collapse_time < 12.0  # within two seconds of the onset
            assert run.t[-1] > 10.0 and run.t[1] - run.t[0] == pytest.approx(0.005)
    assert len(data["literal"]) == len(SETTINGS) * len(rows)


def test_the_yaw_claim_is_measured_in_degrees(report):
    import math

    res, tables, _ = report
    measured = {r[0]: r[1] for r in tables["claims"][1:]}[
        "yaw: BSC 10^17 better than PD, SMC last"]
    for c in ("pd", "smc", "bsc-paper"):
        v = res.runs[("ideal", "paper-nominal", c)].metrics["sse_psi"]  # rad in the data
        shown = measured.split(f"{c} (")[1].split(" deg")[0]
        assert float(shown) == pytest.approx(math.degrees(v), rel=0.01)
    assert "rad" not in measured


def test_noise_runs_and_their_specification_are_in_the_data_files(report):
    from quadbench.scenarios import scenario

    res, tables, data = report
    std = scenario("helix-noise").noise_std
    assert [n["std"] for n in data["noise"]["std"]] == list(std)
    assert data["noise"]["rate_hz"] == pytest.approx(1000.0)
    rows = [r for r in data["runs"] if r["scenario"] == "helix-noise"]
    assert {r["controller"] for r in rows} == set(res.noise)
    for r in rows:
        assert r["tv_u2"] == res.noise[r["controller"]]["tv_u2_noisy"]
    # the page's noise table shows the same numbers
    shown = [float(r[1]) for r in tables["noise-spec"][1:]]
    assert shown == pytest.approx(list(std), rel=1e-3)
    noise = {r[0]: r for r in tables["claims"][1:]}[
        "PD amplifies measurement noise (derivative term): more than SMC and BSC"]
    assert "read comparatively" in noise[3]
    for c in ("pd", "smc", "bsc-paper"):
        gain = res.noise[c]["tv_u2_noisy"] / res.noise[c]["tv_u2_clean"]
        assert f"{c} {fmt(gain)}×" in noise[3]


def test_breaking_points_carry_both_scales_and_say_which_the_bar_is(report):
    res, tables, data = report
    for bp in data["breaking_points"]:
        loss = bp["loss_of_control"]
        assert loss["collapse_radius"] == 20.0
        assert loss["bracket"][0] < loss["scale"] <= loss["bracket"][1] + 1e-15
        # a larger tube cannot be left at a smaller force
        assert loss["scale"] >= bp["scale"] * (1 - 0.05)
        assert bp["kind"] in ("tube exit", "loss of control") and bp["reading"]
        if bp["kind"] == "loss of control":
            assert loss["bracket"][0] <= bp["bracket"][1] and bp["bracket"][0] <= \
                loss["bracket"][1]
    summary = {r[0]: r for r in tables["summary-ideal"][2:]}
    assert set(summary) == set(res.controllers)
