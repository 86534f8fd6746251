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
    COLLAPSE_RADIUS,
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
    """PaperResults from real nominal runs and chosen breaking scales.

    ``scales[c]`` is one scale (the same at every radius) or ``{radius: scale}``.
    """
    res = PaperResults(controllers=PAPER_TRIO)
    for setting in SETTINGS:
        for c in PAPER_TRIO:
            sat = saturating and setting == "physical" and c == "smc"
            res.runs[(setting, "paper-nominal", c)] = nominal[(setting, c, sat)]
            by_r = scales[c] if isinstance(scales[c], dict) else \
                {r: scales[c] for r in (COLLAPSE_RADIUS, *ALT_RADII)}
            res.breaking[(setting, c)] = _bp(by_r[COLLAPSE_RADIUS])
            for r in ALT_RADII:
                res.breaking_alt[(setting, c, r)] = _bp(by_r[r])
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


def test_collapse_order_and_numeric_claims_follow_the_paired_brackets(nominal):
    claims = paper_claims(_results(nominal, saturating=False, scales=SEPARATED))
    for setting in SETTINGS:
        order = _claim(claims, f"Collapse order under the growing ramp SMC → PD → BSC ({setting}")
        assert order.verdict == "holds"
        assert "measured smc → pd → bsc-paper at every radius" in order.measured
        assert "smc 0.03 [0.0297, 0.03]" in order.measured  # the bracket is shown
        assert _claim(claims, f"PD collapsed after adding 133.33 % of the first disturbance "
                              f"force ({setting}").verdict == "holds"
        assert _claim(claims, f"BSC collapsed after adding about 50 % of the previous "
                              f"disturbance force ({setting}").verdict == "holds"
    close = paper_claims(_results(nominal, False, {"smc": 0.100, "pd": 0.1005, "bsc-paper": 0.2}))
    order = _claim(close, "Collapse order under the growing ramp SMC → PD → BSC (ideal")
    assert order.verdict == "indistinguishable" and "unresolved at 2 m" in order.why
    assert "smc ≈ pd → bsc-paper" in order.measured
    assert _claim(close, "PD collapsed after adding 133.33 % of the first disturbance force "
                         "(ideal").verdict == "indistinguishable"  # the ratio's interval holds 1
    reversed_ = paper_claims(_results(nominal, False, {"smc": 0.2, "pd": 0.1, "bsc-paper": 0.3}))
    assert _claim(reversed_, "Collapse order under the growing ramp SMC → PD → BSC (ideal"
                  ).verdict == "does not hold"


# the case: pd leaves the tube before smc at every radius, but pd's scale at 3 m
# is above smc's at 1.5 m, so their ranges over the radii overlap (the old, unpaired rule
# said "indistinguishable")
MIXED = {"pd": {1.5: 0.0769, 2.0: 0.1025, 3.0: 0.1538},
         "smc": {1.5: 0.0882, 2.0: 0.1138, 3.0: 0.1600},
         "bsc-paper": {1.5: 0.1680, 2.0: 0.1690, 3.0: 0.1700}}


def test_an_order_is_judged_at_the_same_radius_not_across_radii(nominal):
    res = _results(nominal, False, MIXED)
    lo_pd, hi_pd = res.breaking_range("ideal", "pd")
    lo_smc, hi_smc = res.breaking_range("ideal", "smc")
    assert lo_smc < hi_pd  # the unpaired ranges overlap
    order = _claim(paper_claims(res), "Collapse order under the growing ramp SMC → PD → BSC "
                                      "(ideal")
    assert order.verdict == "does not hold"
    assert "measured pd → smc → bsc-paper at every radius (1.5, 2, 3 m)" in order.measured
    assert "smc before pd: does not hold (after at 1.5 m, after at 2 m, after at 3 m)" \
        in order.why
    ratio = _claim(paper_claims(res), "PD collapsed after adding 133.33 % of the first "
                                      "disturbance force (ideal")
    assert ratio.verdict == "does not hold"
    for r in (1.5, 2.0, 3.0):  # the ratio quoted is the one at that radius
        assert f"{fmt(MIXED['pd'][r] / MIXED['smc'][r])} ({r:g} m)" in ratio.measured


def test_an_order_that_changes_with_the_radius_is_indistinguishable(nominal):
    swap = {"pd": {1.5: 0.05, 2.0: 0.10, 3.0: 0.21},
            "smc": {1.5: 0.08, 2.0: 0.12, 3.0: 0.09},
            "bsc-paper": {1.5: 0.3, 2.0: 0.3, 3.0: 0.3}}
    claims = paper_claims(_results(nominal, False, swap))
    order = _claim(claims, "Collapse order under the growing ramp SMC → PD → BSC (ideal")
    assert order.verdict == "indistinguishable"
    assert "pd → smc → bsc-paper at 1.5 m" in order.measured
    assert "smc → pd → bsc-paper at 3 m" in order.measured
    ratio = _claim(claims, "PD collapsed after adding 133.33 % of the first disturbance "
                           "force (ideal")
    assert ratio.verdict == "indistinguishable" and "depends on the radius" in ratio.why


def test_analytical_claim_is_not_a_measurement(nominal):
    c = _claim(paper_claims(_results(nominal, False, SEPARATED)), "BSC does not cancel")
    assert c.verdict == "analytical" and "not simulated" in c.measured


def test_every_number_of_the_steady_state_claims_is_measured(nominal):
    res = _results(nominal, False, SEPARATED)
    for c in paper_claims(res):
        if c.claim.startswith("No disturbance, steady-state error in"):
            numbers = re.findall(r"\(([0-9.e+-]+)\)", c.measured)
            sse = {fmt(res.runs[("ideal", "paper-nominal", k)].metrics["sse_h"])
                   for k in PAPER_TRIO}
            assert len(numbers) == 3 and set(numbers) == sse


def test_a_quarter_turn_of_the_helix_leaves_the_steady_state_verdicts_unchanged():
    """Shifting the helix's phase by 90° changes where the run ends on the turn: the per-axis
    mean |e_x| over the last 10 % changes, the phase-free verdicts of claims 1-2 do not."""
    import dataclasses
    import math

    from quadbench.experiments.paper import steady_order_claims
    from quadbench.scenarios import scenario
    from quadbench.trajectories import TK_TERMS, Helix, _terms

    @dataclasses.dataclass(frozen=True)
    class ShiftedHelix(Helix):
        phase: float = math.pi / 2

        def _own_program(self):
            return self._program(TK_TERMS, _terms(
                (0.0, 0.0, self.radius, self.omega, self.phase),
                (0.0, 0.0, self.radius, self.omega, self.phase + math.pi / 2),
                (0.0, self.climb)))

    base = scenario("paper-nominal")
    shifted = dataclasses.replace(base, name="paper-nominal-shifted",
                                  trajectory=ShiftedHelix())
    kw = SETTINGS["ideal"]
    m0 = {c: qb.simulate(c, base, log_every=0, **kw).metrics for c in PAPER_TRIO}
    m1 = {c: qb.simulate(c, shifted, log_every=0, **kw).metrics for c in PAPER_TRIO}
    # the shift moves the per-axis steady errors (so a verdict on them would depend on it)
    assert any(abs(m1[c]["sse_x"] - m0[c]["sse_x"]) > 0.2 * m0[c]["sse_x"] for c in PAPER_TRIO)
    for c in PAPER_TRIO:
        assert m1[c]["sse_h"] == pytest.approx(m0[c]["sse_h"], rel=0.02), c
    v0 = [(c.claim, c.verdict) for c in steady_order_claims(m0)]
    v1 = [(c.claim, c.verdict) for c in steady_order_claims(m1)]
    assert v0 == v1


def test_the_measured_ideal_collapse_order_is_pd_smc_bsc_paper_at_every_radius(nominal):
    """The acceptance case of issue 29: real searches at 1 %, paired by radius."""
    from quadbench.experiments.breaking import breaking_point

    res = _results(nominal, False, SEPARATED)
    kw = SETTINGS["ideal"]
    for c in PAPER_TRIO:
        shared = {}
        for r in sorted((COLLAPSE_RADIUS, *ALT_RADII)):
            b = breaking_point(c, "paper-ramp", rel_tol=0.01, collapse_radius=r,
                               shared=shared, **kw)
            if r == COLLAPSE_RADIUS:
                res.breaking[("ideal", c)] = b
            else:
                res.breaking_alt[("ideal", c, r)] = b
    res.feasibility["ideal"] = {"s_max": 0.1745}
    order = _claim(paper_claims(res), "Collapse order under the growing ramp SMC → PD → BSC "
                                      "(ideal")
    assert order.verdict == "does not hold"
    assert order.measured.startswith("measured pd → smc → bsc-paper at every radius")
    # pd's tube exit is its steady offset reaching the radius: S/R the same at every radius
    pd = res.by_radius("ideal", "pd")
    assert {round(b.scale / r, 4) for r, b in pd.items()} == {0.0513}


def test_the_noise_claim_holds_only_if_pd_adds_the_most_variation_at_every_seed(nominal):
    res = _results(nominal, False, SEPARATED)
    title = "PD amplifies measurement noise (derivative term): more than SMC and BSC"

    def verdict(pd_seeds):
        res.noise = {"pd": {"tv_u2_noisy": pd_seeds[0], "tv_u2_clean": 1.0,
                            "tv_u2_noisy_seeds": pd_seeds},
                     "smc": {"tv_u2_noisy": 60.0, "tv_u2_clean": 50.0,
                             "tv_u2_noisy_seeds": [60.0, 60.0, 60.0]},
                     "bsc-paper": {"tv_u2_noisy": 3.0, "tv_u2_clean": 1.0,
                                   "tv_u2_noisy_seeds": [3.0, 3.0, 3.0]}}
        return _claim(paper_claims(res), title)

    c = verdict([20.0, 30.0, 25.0])  # pd adds 19-29, smc 10: at every seed
    assert c.verdict == "holds" and "pd's at every one of 3 seeds" in c.why
    assert "pd 20×" in c.why  # the gain of seed 0
    c = verdict([20.0, 5.0, 25.0])  # seed 1: smc adds more
    assert c.verdict == "indistinguishable" and "by seed: pd, smc, pd" in c.why
    assert verdict([5.0, 5.0, 5.0]).verdict == "does not hold"
