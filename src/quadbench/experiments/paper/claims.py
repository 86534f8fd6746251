"""The paper's claims checked against a reproduction: the verdicts and every sentence.

Each claim of the paper is measured from :class:`~.results.PaperResults`
(:func:`paper_claims`); a claim checked by reading the equations says "analytical".
:func:`fmt` writes a measured number for a sentence, and :func:`literal_thrust` is the
thrust that holding the paper's literal 9 N per axis needs (the claims and the report's
statements quote it).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from ...control.registry import controller_spec
from ...metrics import NUMERICAL_FLOOR
from ...params import QuadParams
from .results import (
    ALT_RADII,
    COLLAPSE_RADIUS,
    LITERAL_SCALE,
    PAPER_TRIO,
    SETTINGS,
    Claim,
    PaperResults,
)

__all__ = ["ThrustNeed", "fmt", "literal_thrust", "paper_claims"]


def fmt(v: float | None, digits: int = 3) -> str:
    """Format a measured number for a sentence: never a bare 0 for a small value.

    An exact zero is written "exactly 0", values below :data:`NUMERICAL_FLOOR` are marked
    as round-off, and small values use scientific notation instead of rounding to 0.
    """
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    if v == 0:
        return "exactly 0"
    if abs(v) < NUMERICAL_FLOOR:
        return f"{v:.1e} (numerical floor)"
    if abs(v) < 1e-3:
        return f"{v:.{max(digits - 1, 1)}e}"
    return f"{v:.{digits}g}"


def _rank(values: dict[str, float]) -> str:
    return " < ".join(f"{k} ({fmt(v)})" for k, v in sorted(values.items(), key=lambda kv: kv[1]))


def _rank_deg(values: dict[str, float]) -> str:
    """:func:`_rank` of angles given in rad, shown in degrees (the floor judged in rad)."""
    def one(v: float) -> str:
        d = math.degrees(v)
        return f"{d:.1e} deg, numerical floor" if 0 < abs(v) < NUMERICAL_FLOOR else \
            f"{fmt(d)} deg"
    return " < ".join(f"{k} ({one(v)})" for k, v in sorted(values.items(), key=lambda kv: kv[1]))


def _order_claims(res: PaperResults) -> list[Claim]:
    nom = {c: res.runs[("ideal", "paper-nominal", c)].metrics for c in PAPER_TRIO}
    bsc = res.runs.get(("ideal", "paper-nominal", "bsc"))
    out: list[Claim] = []
    for ax in ("x", "y"):
        vals = {c: nom[c][f"sse_{ax}"] for c in PAPER_TRIO}
        order = sorted(vals, key=vals.__getitem__)
        floor = max(vals.values()) < NUMERICAL_FLOOR
        verdict = "not meaningful" if floor else (
            "holds" if order == ["smc", "pd", "bsc-paper"] else "does not hold")
        why = (f"mean |e_{ax}| over the last 10 % of the helix (paper model, ideal actuators): "
               f"smallest {order[0]} ({fmt(vals[order[0]])} m), largest {order[-1]} "
               f"({fmt(vals[order[-1]])} m)")
        if bsc is not None:
            why += (f"; the same backstepping law with reference feedforward (bsc) gives "
                    f"{fmt(bsc.metrics[f'sse_{ax}'])} m against bsc-paper's "
                    f"{fmt(vals['bsc-paper'])} m")
        out.append(Claim(f"No disturbance, steady-state error in {ax}: SMC < PD < BSC",
                         _rank(vals), verdict, why))
    z = {c: nom[c]["sse_z"] for c in PAPER_TRIO}
    ratio = z["smc"] / z["bsc-paper"] if z["bsc-paper"] > 0 else math.inf
    floor = min(z["smc"], z["bsc-paper"]) < NUMERICAL_FLOOR
    best = min(z, key=z.__getitem__)
    g = res.gains.get("bsc-paper") or controller_spec("bsc-paper").default_gains()
    k1, k2 = g.as_dict()["k1_z"], g.as_dict()["k2_z"]
    climb = 0.2  # the helix's żd [m/s]
    offset = (k1 + k2) * climb / (1 + k1 * k2)
    out.append(Claim(
        "z: SMC 10^12 times worse than BSC, PD best", f"{_rank(z)}; SMC/BSC = {fmt(ratio)}",
        "not meaningful" if floor else ("holds" if ratio > 1e11 and best == "pd"
                                        else "does not hold"),
        (f"SMC/BSC = {fmt(ratio)} compares an error at round-off" if floor else
         f"{best} is best and SMC/BSC = {fmt(ratio)} (claimed 10^12); bsc-paper's z error "
         f"{fmt(z['bsc-paper'])} m is the ramp offset (k1+k2)żd/(1+k1k2) = {fmt(offset)} m "
         f"of its missing feedforward (k1 = {k1:g}, k2 = {k2:g}, żd = {climb:g} m/s)")))
    psi = {c: nom[c]["sse_psi"] for c in PAPER_TRIO}
    low = min(psi, key=psi.__getitem__)
    ratio_pd = psi["pd"] / psi["bsc-paper"] if psi["bsc-paper"] > 0 else math.inf
    at_floor = [c for c in PAPER_TRIO if psi[c] < NUMERICAL_FLOOR]
    if at_floor:
        verdict = "not meaningful"
        why = (f"ψd = 0 and nothing excites yaw in the paper model; {', '.join(at_floor)} "
               f"{'is' if len(at_floor) == 1 else 'are'} below the numerical floor "
               f"{NUMERICAL_FLOOR:g} rad = {math.degrees(NUMERICAL_FLOOR):.1e} deg (round-off), "
               f"so PD/BSC = {fmt(ratio_pd)} measures "
               "floating-point noise, not control")
    else:
        verdict = "holds" if ratio_pd >= 1e16 and max(psi, key=psi.__getitem__) == "smc" \
            else "does not hold"
        why = f"PD/BSC = {fmt(ratio_pd)} (claimed 10^17); smallest {low}"
    out.append(Claim("yaw: BSC 10^17 better than PD, SMC last", _rank_deg(psi), verdict, why))
    return out


def _pair_verdict(res: PaperResults, setting: str, first: str, second: str) -> str:
    """Return whether ``first`` breaks before ``second``, resolution included.

    ``holds`` if provably before, ``does not hold`` if provably after, else
    ``indistinguishable`` (their breaking ranges overlap).
    """
    lo1, hi1 = res.breaking_range(setting, first)
    lo2, hi2 = res.breaking_range(setting, second)
    if hi1 < lo2:
        return "holds"
    if hi2 < lo1:
        return "does not hold"
    return "indistinguishable"


def _bp_text(res: PaperResults, setting: str, c: str) -> str:
    b = res.breaking[(setting, c)]
    lo, hi = res.breaking_range(setting, c)
    return (f"{c} {fmt(b.scale, 4)} [{fmt(b.bracket[0], 4)}, {fmt(b.bracket[1], 4)}], "
            f"range {fmt(lo, 4)}–{fmt(hi, 4)}")


def _collapse_claims(res: PaperResults, setting: str) -> list[Claim]:
    radii = ", ".join(f"{r:g}" for r in (COLLAPSE_RADIUS, *ALT_RADII))
    tol = "5 %" if res.quick else "1 %"
    bound = res.feasibility[setting]["s_max"]
    bp = {c: res.breaking[(setting, c)].scale for c in PAPER_TRIO}
    order = sorted(bp, key=bp.__getitem__)
    pairs = [("smc", "pd"), ("pd", "bsc-paper")]
    verdicts = [_pair_verdict(res, setting, a, b) for a, b in pairs]
    if "does not hold" in verdicts:
        verdict = "does not hold"
    elif all(v == "holds" for v in verdicts):
        verdict = "holds"
    else:
        verdict = "indistinguishable"
    above = [c for c in PAPER_TRIO if bp[c] > bound]
    pair_text = "; ".join(
        f"{a} before {b}: {v}" + (" (ranges overlap)" if v == "indistinguishable" else "")
        for (a, b), v in zip(pairs, verdicts, strict=True))
    measured = ("breaking scales [bisection bracket] and their range over collapse radii "
                f"{radii} m: " + "; ".join(_bp_text(res, setting, c) for c in order))
    why = (f"breaking scale = smallest ramp scale whose run leaves the 2 m tube (bisection to "
           f"{tol}); measured order {' → '.join(order)}; {pair_text}; feasibility bound "
           f"s ≤ {fmt(bound, 4)}: "
           + ("every breaking scale is at or below it" if not above else
              f"{', '.join(above)} above it"))
    out = [Claim(f"Collapse order under the growing ramp SMC → PD → BSC ({setting} setting)",
                 measured, verdict, why)]

    def ratio_range(num: str, den: str) -> tuple[float, float, float]:
        lo_n, hi_n = res.breaking_range(setting, num)
        lo_d, hi_d = res.breaking_range(setting, den)
        return (bp[num] / bp[den], lo_n / hi_d if hi_d > 0 else 0.0,
                hi_n / lo_d if lo_d > 0 else math.inf)

    for num, den, claimed, reading, other, text in (
            ("pd", "smc", (7 / 3, 7 / 3),
             "s_PD = (1 + 133.33 %) s_SMC = 2.33 s_SMC, SMC being the first to collapse",
             (4 / 3, "s_PD = 1.33 s_SMC (133.33 % of the force)"),
             "PD collapsed after adding 133.33 % of the first disturbance force"),
            ("bsc-paper", "pd", (1.4, 1.6), "s_BSC = 1.5 s_PD (about 50 % more: 40–60 %)", None,
             "BSC collapsed after adding about 50 % of the previous disturbance force")):
        r, rlo, rhi = ratio_range(num, den)
        if rhi < claimed[0] or rlo > claimed[1]:
            v = "does not hold"
        elif rlo <= 1.0 <= rhi:
            v = "indistinguishable"
        else:
            v = "holds"
        why = (f"read as {reading}; measured ratio "
               f"{fmt(r)} at 2 m, {fmt(rlo)}–{fmt(rhi)} over the breaking ranges")
        if v == "indistinguishable":
            why += " (it contains 1: the two collapse at scales that cannot be told apart)"
        if other is not None:
            inside = rlo <= other[0] <= rhi
            why += f"; the other reading, {other[1]}, is {'inside' if inside else 'outside'} it"
        first = min(bp, key=bp.__getitem__)
        why += f"; first to collapse here: {first}"
        out.append(Claim(f"{text} ({setting} setting)",
                         f"s_{num}/s_{den} = {fmt(r)} (range {fmt(rlo)}–{fmt(rhi)})", v, why))
    return out


class ThrustNeed(NamedTuple):
    """What holding a constant force at rest takes (:func:`literal_thrust`)."""

    thrust: float
    """Thrust that holds the force [N]."""
    weight: float
    """The vehicle's weight m g [N]."""
    lean: float
    """Angle of the thrust from vertical [deg] (above 90°: pointing below the horizon)."""

    @property
    def ratio(self) -> float:
        """Thrust over weight [-]."""
        return self.thrust / self.weight


def literal_thrust(params: QuadParams | None = None,
                   force: float = 9.0 * LITERAL_SCALE) -> ThrustNeed:
    """Return the thrust that holds ``force`` [N] on each axis at rest, against gravity.

    Parameters
    ----------
    params : QuadParams or None
        The vehicle (default: the paper's, :meth:`QuadParams.paper`).
    force : float
        Force per axis [N]; the default is the paper's literal ramp at its cap, 9 N
        (:data:`~.results.LITERAL_SCALE`).

    Returns
    -------
    ThrustNeed
        ``thrust`` = ‖(F, F, F − m g)‖, the weight, the lean from vertical and their
        ``ratio``: the paper's 9 N on its 0.2 kg vehicle needs about 7.4× the weight,
        leaning past the horizon (inverted flight).
    """
    p = params if params is not None else QuadParams.paper()
    w = p.m * p.g
    thrust = math.sqrt(2 * force**2 + (w - force) ** 2)
    lean = math.degrees(math.atan2(math.hypot(force, force), w - force))
    return ThrustNeed(thrust, w, lean)


def _literal_claim(res: PaperResults) -> Claim:
    thrust, w, lean = literal_thrust()
    bound = res.feasibility["physical"]["s_max"]
    parts, held = [], []
    for setting in SETTINGS:
        for c in ("bsc-paper", "bsc"):
            r = res.literal.get((setting, c))
            if r is None:
                continue
            if r.ok:
                held.append(f"{c} ({setting})")
                parts.append(f"{c} ({setting}) holds")
            else:
                parts.append(f"{c} ({setting}) collapses at t = {fmt(r.collapse_time, 4)} s")
    n_all = len(res.literal)
    n_failed = sum(1 for r in res.literal.values() if not r.ok)
    measured = (f"s = {LITERAL_SCALE:g} (9 N per axis): {'; '.join(parts)}; "
                f"{n_failed} of {n_all} runs collapse")
    verdict = "holds" if parts and len(held) == len(parts) else "does not hold"
    return Claim(
        "The 9 N per axis ramp can be rejected by BSC", measured, verdict,
        f"holding 9 N per axis needs a thrust of {fmt(thrust)} N = {fmt(thrust / w)}× the "
        f"weight ({fmt(w)} N), leaning {fmt(lean)}° from vertical (F_z = 9 N > m g: "
        f"inverted flight); s = {LITERAL_SCALE:g} is {fmt(LITERAL_SCALE / bound)}× the "
        f"physical bound {fmt(bound, 4)}")


def _input_claims(res: PaperResults) -> list[Claim]:
    out: list[Claim] = []
    n = res.noise
    if n:
        noisy = {c: n[c]["tv_u2_noisy"] for c in n}
        gain = {c: n[c]["tv_u2_noisy"] / n[c]["tv_u2_clean"] if n[c]["tv_u2_clean"] > 0
                else math.inf for c in n}
        gains_text = ", ".join(f"{c} {fmt(v)}" for c, v in gain.items())
        top = max(noisy, key=noisy.__getitem__)
        out.append(Claim(
            "PD amplifies measurement noise (derivative term)",
            "U2 total variation with sensor noise: " + _rank(noisy),
            "holds" if top == "pd" else "does not hold",
            f"helix with seeded sensor noise (helix-noise) against the clean helix: noise "
            f"multiplies U2's total variation by {gains_text}"
            f"; the largest total variation with noise is {top}'s ({fmt(noisy[top])} N)"))
    tv = {c: res.runs[("ideal", "paper-nominal", c)].metrics["tv_u2"] for c in PAPER_TRIO}
    top = max(tv, key=tv.__getitem__)
    rest = {c: v for c, v in tv.items() if c != "smc"}
    nxt = max(rest, key=rest.__getitem__)
    out.append(Claim(
        "SMC is not continuous (chattering)", f"U2 total variation {_rank(tv)}",
        "holds" if top == "smc" else "does not hold",
        f"U2 total variation on the clean helix (ideal setting): smc's is "
        f"{fmt(tv['smc'] / tv[nxt]) if tv[nxt] > 0 else '∞'}× {nxt}'s, the largest of the "
        f"others"))
    sat = {c: res.runs[("physical", "paper-nominal", c)].metrics["sat_fraction"]
           for c in PAPER_TRIO}
    steps = {c: res.runs[("physical", "paper-nominal", c)].metrics["t_end"] for c in PAPER_TRIO}
    top = max(sat, key=sat.__getitem__)
    if max(sat.values()) == 0.0:
        why = ("no rotor reaches its speed limits on the helix with these gains (physical "
               "setting): every saturated fraction is exactly 0")
    else:
        clipping = [c for c in PAPER_TRIO if sat[c] > 0]
        why = (f"{top} clips a rotor on {fmt(100 * sat[top])} % of the control steps of the "
               f"{fmt(steps[top], 4)} s helix, the most of the three; rotors reach their "
               f"limits for {', '.join(clipping)}")
    out.append(Claim(
        "SMC's gains saturate the actuators",
        f"fraction of control steps with a clipped rotor (physical setting) {_rank(sat)}",
        "holds" if max(sat.values()) > 0 and top == "smc" else "does not hold", why))
    out.append(Claim(
        "BSC does not cancel system nonlinearities",
        "– (read from the equations, not simulated)", "analytical",
        "the paper's own roll, pitch and yaw laws (eqs. 19–23) subtract the model terms "
        "a1θ̇ψ̇ − a2θ̇Ωr, a3φ̇ψ̇ + a4φ̇Ωr, a5φ̇θ̇ divided by b: exact cancellation "
        "(docs/model.md §5, §9)"))
    return out


def paper_claims(res: PaperResults) -> list[Claim]:
    """Check each claim of the paper against ``res``; every sentence is computed from it."""
    out = _order_claims(res)
    for setting in SETTINGS:
        out.extend(_collapse_claims(res, setting))
    if res.literal:
        out.append(_literal_claim(res))
    out.extend(_input_claims(res))
    return out


