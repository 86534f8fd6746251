"""The report shows breaking points with their resolution, the numeric collapse claims and
the literal 9 N ramp, and its verdicts follow the numbers (issue 13)."""

import json
from html.parser import HTMLParser

import pytest

from quadbench.experiments.paper import ALT_RADII, LITERAL_SCALE, SETTINGS, fmt, run_paper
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
            b = res.breaking[(setting, c)]
            assert f"{c} {fmt(b.scale, 4)} [{fmt(b.bracket[0], 4)}, {fmt(b.bracket[1], 4)}]" \
                in measured
        # "indistinguishable" exactly where an adjacent pair's ranges overlap
        overlap = any(
            not (res.breaking_range(setting, a)[1] < res.breaking_range(setting, b)[0]
                 or res.breaking_range(setting, b)[1] < res.breaking_range(setting, a)[0])
            for a, b in (("smc", "pd"), ("pd", "bsc-paper")))
        assert (verdict == "indistinguishable") == (
            overlap and "does not hold" not in why.split("feasibility")[0])
        for text in ("PD collapsed after adding 133.33 % of the first disturbance force",
                     "BSC collapsed after adding about 50 % of the previous disturbance force"):
            m, v, w = claims[f"{text} ({setting} setting)"]
            assert v in ("holds", "does not hold", "indistinguishable") and "range" in m
    assert any(v[1] == "indistinguishable" for v in claims.values())  # it does apply here
    assert claims["BSC does not cancel system nonlinearities"][1] == "analytical"
    assert all("(0)" not in " ".join(v) for v in claims.values())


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
    rows = tables["literal"][1:]
    assert {(r[0], r[1]) for r in rows} == {(s, c) for s in SETTINGS for c in res.controllers}
    for r in rows:
        run = res.literal[(r[0], r[1])]
        assert run.config["disturbance_scale"] == LITERAL_SCALE
        assert r[2] == str(run.status) == "collapsed"
        assert r[3] == fmt(run.collapse_time, 5)
        assert 10.0 < run.collapse_time < 12.0  # within two seconds of the onset
        assert run.t[-1] > 10.0 and run.t[1] - run.t[0] == pytest.approx(0.005)
    assert len(data["literal"]) == len(rows)
