"""The claims table: every sentence follows the numbers it explains (issue 13).

The claims are computed from a PaperResults built here from real runs (nominal helix,
one with gains that do saturate the rotors) and from breaking points chosen to exercise
each verdict: separated, overlapping and reversed ranges, and ratios on and off the
paper's numbers.
"""

import re

import pytest

import quadbench as qb
from quadbench.experiments.breaking import BreakingPoint
from quadbench.experiments.paper import (
    ALT_RADII,
    PAPER_TRIO,
    SETTINGS,
    PaperResults,
    fmt,
    paper_claims,
)

SATURATING_SMC = {"k_att": 200.0, "k_yaw": 20.0}  # clips a rotor on ~6 % of the steps


@pytest.fixture(scope="module")
def nominal():
    out = {}
    for setting, kw in SETTINGS.items():
        for c in PAPER_TRIO:
            out[(setting, c, False)] = qb.simulate(c, "paper-nominal", log_every=0, **kw)
    out[("physical", "smc", True)] = qb.simulate("smc", "paper-nominal", log_every=0,
                                                 gains=SATURATING_SMC, **SETTINGS["physical"])
    return out


def _bp(scale, width=0.01):
    return BreakingPoint(scale, (scale * (1 - width), scale), 10)


def _results(nominal, saturating, scales):
    res = PaperResults(controllers=PAPER_TRIO)
    for setting in SETTINGS:
        for c in PAPER_TRIO:
            sat = saturating and setting == "physical" and c == "smc"
            res.runs[(setting, "paper-nominal", c)] = nominal[(setting, c, sat)]
            res.breaking[(setting, c)] = _bp(scales[c])
            for r in ALT_RADII:
                res.breaking_alt[(setting, c, r)] = _bp(scales[c])
        res.feasibility[setting] = {"s_max": 0.2}
    return res


def _claim(claims, start):
    (c,) = [c for c in claims if c.claim.startswith(start)]
    return c


SEPARATED = {"smc": 0.03, "pd": 0.07, "bsc-paper": 0.105}  # 7/3 and 1.5 exactly


def test_saturation_why_agrees_with_the_measured_fraction(nominal):
    res = _results(nominal, saturating=True, scales=SEPARATED)
    c = _claim(paper_claims(res), "SMC's gains saturate")
    sat = nominal[("physical", "smc", True)].metrics["sat_fraction"]
    assert sat > 0.01
    assert c.verdict == "holds"
    assert "no rotor reaches" not in c.why
    assert f"{fmt(100 * sat)} %" in c.why and "smc clips a rotor" in c.why
    assert f"smc ({fmt(sat)})" in c.measured


def test_no_saturation_says_so_and_prints_no_bare_zero(nominal):
    claims = paper_claims(_results(nominal, saturating=False, scales=SEPARATED))
    c = _claim(claims, "SMC's gains saturate")
    assert c.verdict == "does not hold" and "exactly 0" in c.why
    for cl in claims:
        assert "(0)" not in cl.measured + cl.why, cl


def test_collapse_order_and_numeric_claims_follow_the_ranges(nominal):
    claims = paper_claims(_results(nominal, saturating=False, scales=SEPARATED))
    for setting in SETTINGS:
        order = _claim(claims, f"Collapse order under the growing ramp SMC → PD → BSC ({setting}")
        assert order.verdict == "holds"
        assert "[0.0297, 0.03]" in order.measured  # the bracket is shown
        assert _claim(claims, f"PD collapsed after adding 133.33 % of the first disturbance "
                              f"force ({setting}").verdict == "holds"
        assert _claim(claims, f"BSC collapsed after adding about 50 % of the previous "
                              f"disturbance force ({setting}").verdict == "holds"
    close = paper_claims(_results(nominal, False, {"smc": 0.100, "pd": 0.1005, "bsc-paper": 0.2}))
    order = _claim(close, "Collapse order under the growing ramp SMC → PD → BSC (ideal")
    assert order.verdict == "indistinguishable" and "ranges overlap" in order.why
    assert _claim(close, "PD collapsed after adding 133.33 % of the first disturbance force "
                         "(ideal").verdict == "does not hold"
    reversed_ = paper_claims(_results(nominal, False, {"smc": 0.2, "pd": 0.1, "bsc-paper": 0.3}))
    assert _claim(reversed_, "Collapse order under the growing ramp SMC → PD → BSC (ideal"
                  ).verdict == "does not hold"


def test_analytical_claim_is_not_a_measurement(nominal):
    c = _claim(paper_claims(_results(nominal, False, SEPARATED)), "BSC does not cancel")
    assert c.verdict == "analytical" and "not simulated" in c.measured


def test_every_number_in_a_why_of_the_steady_state_claims_is_measured(nominal):
    res = _results(nominal, False, SEPARATED)
    for c in paper_claims(res):
        if c.claim.startswith("No disturbance, steady-state error in x"):
            numbers = re.findall(r"\(([0-9.e+-]+) m\)", c.why)
            sse = {fmt(res.runs[("ideal", "paper-nominal", k)].metrics["sse_x"])
                   for k in PAPER_TRIO}
            assert numbers and set(numbers) <= sse
