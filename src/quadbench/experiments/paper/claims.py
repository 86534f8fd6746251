"""The paper's claims checked against a reproduction: the verdicts and every sentence.

Each claim of the paper is measured from :class:`~.results.PaperResults`
(:func:`paper_claims`); a claim checked by reading the equations says "analytical".
:func:`fmt` writes a measured number for a sentence, and :func:`literal_thrust` is the
thrust that holding the paper's literal 9 N per axis needs (the claims and the report's
statements quote it).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from ...control.registry import controller_spec
from ...metrics import NUMERICAL_FLOOR
from ...params import QuadParams
from .results import (
    LITERAL_SCALE,
    PAPER_TRIO,
    SETTINGS,
    Claim,
    PaperResults,
)

__all__ = ["ThrustNeed", "fmt", "literal_thrust", "measured_order", "paired_order", "paired_ratio",
           "paper_claims", "steady_order_claims"]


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
    """Rank ``values`` as ``a (1) < b (2) = c (2)``, with "=" between equal values."""
    items = sorted(values.items(), key=lambda kv: kv[1])
    out = f"{items[0][0]} ({fmt(items[0][1])})" if items else ""
    for (_k0, v0), (k, v) in zip(items, items[1:], strict=False):
        out += f" {'=' if v == v0 else '<'} {k} ({fmt(v)})"
    return out


def _rank_deg(values: dict[str, float]) -> str:
    """:func:`_rank` of angles given in rad, shown in degrees (the floor judged in rad)."""
    def one(v: float) -> str:
        d = math.degrees(v)
        return f"{d:.1e} deg, numerical floor" if 0 < abs(v) < NUMERICAL_FLOOR else \
            f"{fmt(d)} deg"
    items = sorted(values.items(), key=lambda kv: kv[1])
    out = f"{items[0][0]} ({one(items[0][1])})" if items else ""
    for (_k0, v0), (k, v) in zip(items, items[1:], strict=False):
        out += f" {'=' if v == v0 else '<'} {k} ({one(v)})"
    return out


def _gain_dict(res: PaperResults, c: str) -> dict[str, float]:
    g = res.gains.get(c) or controller_spec(c).default_gains()
    return g.as_dict()


def steady_order_claims(nom: dict[str, dict[str, float]],
                        bsc: dict[str, float] | None = None) -> list[Claim]:
    """Check the paper's steady-state order claims in x and y, phase-free.

    On the helix a law's steady error is (nearly) constant in the path frame, so e_x and
    e_y are the same sinusoid a quarter turn apart and mean |e_x| over the last 10 % of
    the run (a tenth of the turn) depends on where the run ends. Both claims are judged
    on the steady horizontal error ``sse_h`` (mean ‖e_h‖ over the last 10 %), which does
    not; the per-axis means are quoted for comparison.

    Parameters
    ----------
    nom : dict
        ``controller -> metrics`` of the nominal helix for :data:`PAPER_TRIO`.
    bsc : dict or None
        Metrics of ``bsc`` on the same helix (quoted in the sentence).
    """
    vals = {c: nom[c]["sse_h"] for c in PAPER_TRIO}
    order = sorted(vals, key=vals.__getitem__)
    floor = max(vals.values()) < NUMERICAL_FLOOR
    verdict = "not meaningful" if floor else (
        "holds" if order == ["smc", "pd", "bsc-paper"] else "does not hold")
    split = "; ".join(
        f"{c} {fmt(nom[c]['sse_along'])} m along track, {fmt(nom[c]['sse_cross'])} m "
        f"across" for c in order)
    out: list[Claim] = []
    for ax in ("x", "y"):
        why = (f"phase-free steady error: mean horizontal error ‖e_h‖ over the last 10 % of "
               f"the helix (paper model, ideal actuators); on the helix e_x and e_y are the "
               f"same sinusoid a quarter turn apart, so x and y have the same steady error; "
               f"in the path frame (reference − vehicle): {split}; smallest {order[0]}, "
               f"largest {order[-1]}; mean |e_{ax}| over the same window (a tenth of the "
               f"turn, so it depends on where the run ends) would give "
               + ", ".join(f"{c} {fmt(nom[c][f'sse_{ax}'])} m" for c in order))
        if bsc is not None:
            why += (f"; the same backstepping law with reference feedforward (bsc) gives "
                    f"{fmt(bsc['sse_h'])} m against bsc-paper's {fmt(vals['bsc-paper'])} m")
        out.append(Claim(f"No disturbance, steady-state error in {ax}: SMC < PD < BSC",
                         "steady ‖e_h‖ " + _rank(vals), verdict, why))
    return out


def _z_claim(res: PaperResults) -> Claim:
    nom = {c: res.runs[("ideal", "paper-nominal", c)].metrics for c in res.controllers
           if ("ideal", "paper-nominal", c) in res.runs}
    z = {c: nom[c]["sse_z"] for c in PAPER_TRIO}
    best = min(z, key=z.__getitem__)
    bscs = [c for c in ("bsc-paper", "bsc") if c in nom]
    ratios = {c: z["smc"] / nom[c]["sse_z"] if nom[c]["sse_z"] > 0 else math.inf
              for c in bscs}
    g = _gain_dict(res, "bsc-paper")
    k7, k8 = g["k1_z"], g["k2_z"]
    climb = 0.2  # the helix's żd [m/s]
    offset = (k7 + k8) * climb / (1 + k7 * k8)
    floor = [c for c in bscs if nom[c]["sse_z"] < NUMERICAL_FLOOR]
    big = [c for c, r in ratios.items() if r > 1e11 and c not in floor]
    verdict = "holds" if big and best == "pd" else "does not hold"
    parts = []
    for c in bscs:
        r = ratios[c]
        if c in floor:
            parts.append(f"SMC/{c} = {fmt(r)} compares with an error at round-off")
        else:
            parts.append(f"SMC/{c} = {fmt(r)}: the paper's direction "
                         f"{'holds' if r > 1 else 'does not hold'}, its size (10^12) "
                         f"{'holds' if r > 1e11 else 'does not'}")
    why = (f"{best} has the smallest steady z error; " + "; ".join(parts)
           + f"; bsc-paper's z error {fmt(z['bsc-paper'])} m is the ramp offset "
             f"(k7 + k8)żd/(1 + k7k8) = {fmt(offset)} m of its missing feedforward (the "
             f"paper's k7, k8 are our k1_z = {k7:g}, k2_z = {k8:g}; żd = {climb:g} m/s)")
    if "bsc" in nom:
        why += (f"; bsc, with the feedforward, has {fmt(nom['bsc']['sse_z'])} m")
    measured = _rank({**z, **({"bsc": nom["bsc"]["sse_z"]} if "bsc" in nom else {})}) + "; " \
        + ", ".join(f"SMC/{c} = {fmt(ratios[c])}" for c in bscs)
    return Claim("z: SMC 10^12 times worse than BSC, PD best", measured, verdict, why)


def _order_claims(res: PaperResults) -> list[Claim]:
    nom = {c: res.runs[("ideal", "paper-nominal", c)].metrics for c in PAPER_TRIO}
    bsc = res.runs.get(("ideal", "paper-nominal", "bsc"))
    out = steady_order_claims(nom, None if bsc is None else bsc.metrics)
    out.append(_z_claim(res))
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


def paired_order(res: PaperResults, setting: str, first: str, second: str
                 ) -> tuple[str, dict[float, str]]:
    """Whether ``first`` leaves the tube before ``second``, paired by collapse radius.

    At each radius the two bisection brackets are compared: ``before`` if ``first``'s
    bracket lies wholly below ``second``'s, ``after`` if wholly above, ``unresolved`` if
    they overlap. The order holds (or does not hold) only if it is the same and resolved
    at every radius; otherwise the two are indistinguishable.

    Returns
    -------
    verdict : str
        ``holds``, ``does not hold`` or ``indistinguishable``.
    per_radius : dict
        ``radius [m] -> before | after | unresolved``.
    """
    a, b = res.by_radius(setting, first), res.by_radius(setting, second)
    per: dict[float, str] = {}
    for r in a:
        if r not in b:
            continue
        (lo1, hi1), (lo2, hi2) = a[r].bracket, b[r].bracket
        per[r] = "before" if hi1 < lo2 else "after" if hi2 < lo1 else "unresolved"
    kinds = set(per.values())
    verdict = ("holds" if kinds == {"before"} else "does not hold" if kinds == {"after"}
               else "indistinguishable")
    return verdict, per


def measured_order(res: PaperResults, setting: str, names: tuple[str, ...]
                   ) -> dict[float, str]:
    """Return the measured tube-exit order of ``names`` at each collapse radius, as text.

    ``a → b`` where ``a``'s bracket lies wholly below ``b``'s; ``a ≈ b`` where they
    overlap (unresolved at that radius).
    """
    out: dict[float, str] = {}
    radii = res.by_radius(setting, names[0])
    for r in radii:
        bps = {c: res.by_radius(setting, c)[r] for c in names}
        order = sorted(names, key=lambda c: bps[c].scale)
        text = order[0]
        for p, q in zip(order, order[1:], strict=False):
            text += " → " if bps[p].bracket[1] < bps[q].bracket[0] else " ≈ "
            text += q
        out[r] = text
    return out


def _same_everywhere(orders: dict[float, str]) -> str | None:
    vals = set(orders.values())
    return next(iter(vals)) if len(vals) == 1 else None


def _collapse_claims(res: PaperResults, setting: str) -> list[Claim]:
    tol = "5 %" if res.quick else "1 %"
    bound = res.feasibility[setting]["s_max"]
    orders = measured_order(res, setting, PAPER_TRIO)
    radii = list(orders)
    pairs = [("smc", "pd"), ("pd", "bsc-paper")]
    verdicts = [paired_order(res, setting, a, b)[0] for a, b in pairs]
    if "does not hold" in verdicts:
        verdict = "does not hold"
    elif all(v == "holds" for v in verdicts):
        verdict = "holds"
    else:
        verdict = "indistinguishable"
    same = _same_everywhere(orders)
    order_text = (f"{same} at every radius ({', '.join(f'{r:g}' for r in radii)} m)"
                  if same is not None else
                  "; ".join(f"{o} at {r:g} m" for r, o in orders.items()))
    pair_text = "; ".join(
        f"{a} before {b}: {v} ("
        + ", ".join(f"{w} at {r:g} m" for r, w in paired_order(res, setting, a, b)[1].items())
        + ")" for (a, b), v in zip(pairs, verdicts, strict=True))
    measured = "measured " + order_text + "; tube-exit scale [bisection bracket] by radius: " \
        + "; ".join(
            f"{r:g} m: " + ", ".join(
                f"{c} {fmt(res.by_radius(setting, c)[r].scale, 4)} "
                f"[{fmt(res.by_radius(setting, c)[r].bracket[0], 4)}, "
                f"{fmt(res.by_radius(setting, c)[r].bracket[1], 4)}]" for c in PAPER_TRIO)
            for r in radii)
    above = [c for c in PAPER_TRIO if res.breaking[(setting, c)].scale > bound]
    why = (f"each controller's breaking scale is the smallest ramp scale whose run leaves the "
           f"tube (bisection to {tol}), compared at the same collapse radius; an order holds "
           f"or fails only if it is the same at every radius with brackets apart; {pair_text}; "
           f"feasibility bound scale ≤ {fmt(bound, 4)}: "
           + ("every tube-exit scale is at or below it" if not above else
              f"{', '.join(above)} above it"))
    loss = {c: res.loss[(setting, c)] for c in PAPER_TRIO if (setting, c) in res.loss}
    if len(loss) == len(PAPER_TRIO):
        lo_order = sorted(PAPER_TRIO, key=lambda c: loss[c].scale)
        why += ("; by loss of control (a 20 m tube, docs/model.md §8.3) the order is "
                + " → ".join(f"{c} ({fmt(loss[c].scale, 4)})" for c in lo_order))
    out = [Claim(f"Collapse order under the growing ramp SMC → PD → BSC ({setting} setting)",
                 measured, verdict, why)]
    for num, den, claimed, reading, other, text in (
            ("pd", "smc", (7 / 3, 7 / 3),
             "S_pd = (1 + 133.33 %) S_smc = 2.33 S_smc, SMC being the first to collapse",
             (4 / 3, "S_pd = 1.33 S_smc (133.33 % of the force)"),
             "PD collapsed after adding 133.33 % of the first disturbance force"),
            ("bsc-paper", "pd", (1.4, 1.6), "S_bsc = 1.5 S_pd (about 50 % more: 40–60 %)", None,
             "BSC collapsed after adding about 50 % of the previous disturbance force")):
        out.append(_ratio_claim(res, setting, num, den, claimed, reading, other,
                                f"{text} ({setting} setting)"))
    return out


def paired_ratio(res: PaperResults, setting: str, num: str, den: str
                 ) -> dict[float, tuple[float, float, float]]:
    """``radius -> (ratio, low, high)`` of the tube-exit scales num/den at the same radius.

    ``low``–``high`` is the ratio's interval from the two bisection brackets at that radius.
    """
    a, b = res.by_radius(setting, num), res.by_radius(setting, den)
    out = {}
    for r in a:
        if r not in b:
            continue
        (lo_n, hi_n), (lo_d, hi_d) = a[r].bracket, b[r].bracket
        out[r] = (a[r].scale / b[r].scale, lo_n / hi_d if hi_d > 0 else 0.0,
                  hi_n / lo_d if lo_d > 0 else math.inf)
    return out


def _ratio_claim(res: PaperResults, setting: str, num: str, den: str,
                 claimed: tuple[float, float], reading: str,
                 other: tuple[float, str] | None, title: str) -> Claim:
    ratios = paired_ratio(res, setting, num, den)
    per: dict[float, str] = {}
    for r, (_v, lo, hi) in ratios.items():
        if lo <= 1.0 <= hi:
            per[r] = "indistinguishable"
        elif hi < claimed[0] or lo > claimed[1]:
            per[r] = "does not hold"
        else:
            per[r] = "holds"
    kinds = set(per.values())
    v = next(iter(kinds)) if len(kinds) == 1 else "indistinguishable"
    text = "; ".join(f"{fmt(x)} [{fmt(lo)}, {fmt(hi)}] at {r:g} m"
                     for r, (x, lo, hi) in ratios.items())
    why = (f"read as {reading}; measured at the same collapse radius: {text}; "
           + ", ".join(f"{w} at {r:g} m" for r, w in per.items()))
    if len(kinds) > 1:
        why += " (the verdict depends on the radius: not a property of the controllers)"
    if other is not None:
        inside = [r for r, (_x, lo, hi) in ratios.items() if lo <= other[0] <= hi]
        why += (f"; the other reading, {other[1]}, is inside the interval at "
                + (", ".join(f"{r:g} m" for r in inside) if inside else "no radius"))
    bp = {c: res.breaking[(setting, c)].scale for c in PAPER_TRIO}
    why += f"; first to leave the 2 m tube: {min(bp, key=bp.__getitem__)}"
    measured = f"S_{num}/S_{den} = " + ", ".join(
        f"{fmt(x)} ({r:g} m)" for r, (x, _lo, _hi) in ratios.items())
    return Claim(title, measured, v, why)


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
                parts.append(f"{c} ({setting}) stays in the tube")
            else:
                parts.append(f"{c} ({setting}) collapses at t = {fmt(r.collapse_time, 4)} s")
    n_all = len(res.literal)
    n_failed = sum(1 for r in res.literal.values() if not r.ok)
    measured = (f"scale {LITERAL_SCALE:g} (9 N per axis): {'; '.join(parts)}; "
                f"{n_failed} of {n_all} runs collapse")
    verdict = "holds" if parts and len(held) == len(parts) else "does not hold"
    return Claim(
        "The 9 N per axis ramp can be rejected by BSC", measured, verdict,
        f"holding 9 N per axis needs a thrust of {fmt(thrust)} N = {fmt(thrust / w)}× the "
        f"weight ({fmt(w)} N), leaning {fmt(lean)}° from vertical (F_z = 9 N > m g: "
        f"inverted flight); scale {LITERAL_SCALE:g} is {fmt(LITERAL_SCALE / bound)}× the "
        f"physical bound {fmt(bound, 4)}")


def _noise_claim(n: dict[str, dict[str, Any]]) -> Claim:
    """PD amplifies noise more than the other two: judged at every seed (paired by seed)."""
    noisy = {c: v["tv_u2_noisy"] for c, v in n.items()}
    added = {c: v["tv_u2_noisy"] - v["tv_u2_clean"] for c, v in n.items()}
    gain = {c: v["tv_u2_noisy"] / v["tv_u2_clean"] if v["tv_u2_clean"] > 0 else math.inf
            for c, v in n.items()}
    seeds = min(len(v.get("tv_u2_noisy_seeds", [v["tv_u2_noisy"]])) for v in n.values())
    tops = []
    for k in range(seeds):
        per = {c: v.get("tv_u2_noisy_seeds", [v["tv_u2_noisy"]])[k] - v["tv_u2_clean"]
               for c, v in n.items()}
        tops.append(max(per, key=per.__getitem__))
    if set(tops) == {"pd"}:
        verdict = "holds"
    elif "pd" not in tops:
        verdict = "does not hold"
    else:
        verdict = "indistinguishable"
    top_text = (f"{tops[0]}'s at every one of {seeds} seeds" if len(set(tops)) == 1 else
                "by seed: " + ", ".join(tops))
    amplifies = [c for c, v in gain.items() if v > 1]
    gains_text = ", ".join(f"{c} {fmt(v)}×" for c, v in gain.items())
    return Claim(
        "PD amplifies measurement noise (derivative term): more than SMC and BSC",
        "U2 total variation added by sensor noise (seed 0): " + _rank(added),
        verdict,
        f"read comparatively (the paper contrasts PD with its other two laws): helix with "
        f"seeded sensor noise (helix-noise, the noise is specified below the metrics table) "
        f"against the clean helix; noise multiplies U2's total variation by {gains_text} "
        f"(seed 0), so {', '.join(amplifies) or 'none'} "
        f"amplif{'ies' if len(amplifies) == 1 else 'y'} it; the most variation added by the "
        f"noise is {top_text} (seed 0: {fmt(max(added.values()))} N; with noise: "
        f"{_rank(noisy)})")


def _input_claims(res: PaperResults) -> list[Claim]:
    out: list[Claim] = []
    n = {c: v for c, v in res.noise.items() if c in PAPER_TRIO}
    if n:
        out.append(_noise_claim(n))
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


