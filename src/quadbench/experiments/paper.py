"""The paper reproduction: scenarios, settings, breaking points and the paper's claims.

Both paper scenarios for every controller in two settings, breaking points with their
resolution, feasibility bounds, the literal 9 N ramp, and each claim of the paper checked
against the numbers. Every sentence of the claims table is computed from the results
(:func:`paper_claims`); a claim checked by reading the equations says "analytical".
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..control.gains import Gains
from ..control.registry import controller_spec, controllers
from ..metrics import NUMERICAL_FLOOR
from ..params import QuadParams
from ..results import SimResult
from ..scenarios import scenario
from ..sim import IDEAL_TILT, prepare, simulate
from .breaking import BreakingPoint, breaking_point, feasibility_bound, tracking_bound
from .damping import Damping, closed_loop_damping

__all__ = [
    "ALT_RADII", "COLLAPSE_RADIUS", "FIGURE_SET", "LITERAL_LOG_EVERY", "LITERAL_SCALE",
    "PAPER_TRIO", "RAMP_SCALE", "SETTINGS", "Claim", "FairRow", "InputTrace", "PaperResults",
    "fmt", "input_trace", "paper_claims", "real_tilt_deg", "run_paper", "setting_tilt",
]

SETTINGS: dict[str, dict[str, Any]] = {
    "ideal": {"plant": "paper", "actuators": "ideal"},
    "physical": {"plant": "full", "actuators": "physical"},
}
"""The paper's setting (paper model, ideal actuators) and the physical one."""

PAPER_TRIO = ("pd", "smc", "bsc-paper")
"""The paper's three controllers (its BSC is our paper-faithful ``bsc-paper``)."""

FIGURE_SET = PAPER_TRIO + ("bsc",)
"""Controllers that get the paper's figure set (Figs. 2–7) one at a time: the trio and the
enhanced backstepping."""

SCENARIOS = ("paper-nominal", "paper-ramp")
RUN_LOG_EVERY = 10
"""Control steps between log rows of the paper-scenario runs (10 ms)."""
INPUT_WINDOW = 20
"""Control steps per window of the input envelope (20 ms at 1 kHz)."""
ZOOM = (30.0, 30.2)
"""Close-up window of the inputs at the full control rate [s]."""
RAMP_SCALE = 0.05
"""Disturbance scale of the ramp runs: 0.45 N per axis, feasible within 40° (docs/model.md §8)."""

COLLAPSE_RADIUS = 2.0
"""Collapse radius of the breaking points [m] (the default of every run)."""

ALT_RADII = (1.5, 3.0)
"""Collapse radii [m] the breaking search is repeated with (±50 % around 2 m): the
breaking scale's sensitivity to the conventional collapse threshold."""

LITERAL_SCALE = 1.0
"""The paper's literal ramp: 9 N/s from t = 10 s, capped at 9 N on each axis."""

LITERAL_LOG_EVERY = 5
"""Control steps between log rows of the literal runs (5 ms): enough to plot the first
second after the onset, where every controller collapses."""


def setting_tilt(setting: str) -> float:
    """Tilt cone of a setting [rad]: 80° (ideal) or the paper vehicle's ``max_tilt``."""
    return IDEAL_TILT if setting == "ideal" else QuadParams.paper().max_tilt


def real_tilt_deg(res: SimResult) -> np.ndarray:
    """Real tilt ``acos(cos φ cos θ)`` of a logged run [deg], per log row."""
    c = np.cos(res.x[:, 0]) * np.cos(res.x[:, 2])
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


@dataclass(frozen=True)
class InputTrace:
    """The inputs U1–U4 of a run at the full control rate, reduced for plotting.

    A sign-switching law changes U every control step; a log decimated to 10 ms would
    alias that into noise of arbitrary look. Each window of :data:`INPUT_WINDOW` control
    steps keeps the mean (the filtered input) and the extremes (the chattering band), and
    a short close-up keeps every step.

    Attributes
    ----------
    t : ndarray (n,)
        Window centres [s].
    mean, low, high : ndarray (n, 4)
        Mean, minimum and maximum of U over each window [N, N, N, N·m].
    zoom_t : ndarray (m,)
        Control instants of the close-up [s] (:data:`ZOOM`).
    zoom_u : ndarray (m, 4)
        U at every control step of the close-up.
    window : float
        Window length [s].
    """

    t: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    zoom_t: np.ndarray
    zoom_u: np.ndarray
    window: float


def input_trace(res: SimResult, window: int = INPUT_WINDOW,
                zoom: tuple[float, float] = ZOOM) -> InputTrace:
    """Reduce a run logged at every control step to an :class:`InputTrace`."""
    n = res.t.size // window
    u = res.u[:n * window].reshape(n, window, 4)
    t = res.t[:n * window].reshape(n, window).mean(axis=1)
    sel = (res.t >= zoom[0]) & (res.t <= zoom[1])
    step = float(res.t[1] - res.t[0]) if res.t.size > 1 else 0.0
    return InputTrace(t=t, mean=u.mean(axis=1), low=u.min(axis=1), high=u.max(axis=1),
                      zoom_t=res.t[sel], zoom_u=res.u[sel], window=window * step)


def _decimate(res: SimResult, every: int, scn: str) -> SimResult:
    """Return the same run as if logged every ``every`` control steps (rows 0, every, ...).

    The reference rows are those of scenario ``scn``'s trajectory at the rows kept (the
    run's own, which it evaluates at every logged step, are not needed).
    """
    t = res.t[::every]
    return replace(res, t=t, x=res.x[::every], u=res.u[::every],
                   _ref=scenario(scn).trajectory.sample(t), aux=res.aux[::every],
                   s=res.s[::every])


@dataclass(frozen=True)
class Claim:
    """One claim of the paper, what this run measured, and the verdict.

    ``verdict`` is one of ``holds``, ``does not hold``, ``indistinguishable`` (the
    measured difference is within the measurement's resolution), ``not meaningful``
    (it compares round-off) and ``analytical`` (checked by reading the equations, not by
    simulation). ``why`` is computed from the same numbers as ``measured``.
    """

    claim: str
    measured: str
    verdict: str
    why: str


@dataclass(frozen=True)
class FairRow:
    """One controller in the fair comparison: default vs tuned gains.

    ``metrics`` maps a label (e.g. ``"rmse_pos ideal paper-ramp"``) to (default, tuned);
    the tuned entries and objectives are None for a controller without tuned gains.
    """

    controller: str
    default_gains: dict[str, float]
    tuned_gains: dict[str, float] | None
    trials: int | None
    default_objective: float | None
    tuned_objective: float | None
    metrics: dict[str, tuple[float, float | None]]
    tuning: dict[str, Any]
    damping: tuple[Damping | None, Damping | None] = (None, None)
    """Closed-loop damping at hover with the default and the tuned gains."""
    breaking_tol: float = 0.01
    """Relative resolution of the breaking scales (the bisection tolerance)."""

    def concerns(self) -> list[str]:
        """Return what makes the tuned result not an improvement (computed from the numbers).

        A tuned gain set that lowers the breaking scale (beyond the search's resolution)
        or leaves the loop lightly damped (ζ below 0.3) is flagged.
        """
        from .damping import LOW_DAMPING

        out: list[str] = []
        if self.tuned_gains is None:
            return out
        before, after = self.metrics.get("breaking scale ideal", (math.nan, None))
        tol = self.breaking_tol
        if after is not None and math.isfinite(before) and after < before * (1 - tol):
            out.append(f"lowers the breaking scale from {fmt(before, 4)} to {fmt(after, 4)} "
                       f"({fmt(100 * (after / before - 1), 2)} %)")
        d = self.damping[1]
        if d is not None and d.zeta is not None and d.zeta < LOW_DAMPING:
            out.append(f"lightly damped: ζ = {fmt(d.zeta, 2)} < {LOW_DAMPING:g} "
                       f"(pole at {fmt(d.wn, 3)} rad/s)")
        if d is not None and d.zeta is None:
            out.append(f"damping not known ({d.reason})")
        return out


@dataclass
class PaperResults:
    """Everything the report shows.

    Attributes
    ----------
    controllers : tuple of str
        Controllers compared.
    runs : dict
        ``(setting, scenario, controller) -> SimResult`` of the paper scenarios (the ramp
        at :data:`RAMP_SCALE`), logged every 10 control steps.
    breaking : dict
        ``(setting, controller) -> BreakingPoint`` at the 2 m collapse radius, bisection to
        1 % (5 % in quick mode); ``bracket`` is its resolution.
    breaking_alt : dict
        ``(setting, controller, radius) -> BreakingPoint``: the same search with the
        collapse radii of :data:`ALT_RADII`.
    feasibility : dict
        ``setting -> feasibility_bound(...)`` (constant force held at rest).
    tracking : dict
        ``setting -> tracking_bound(...)``: the largest scale at which the helix itself
        can be followed exactly (its acceleration and drag included).
    literal : dict
        ``(setting, controller) -> SimResult`` of the literal ramp (:data:`LITERAL_SCALE`,
        9 N per axis), logged every :data:`LITERAL_LOG_EVERY` control steps until the
        collapse; ``collapse_time`` is the time it left the 2 m tube.
    inputs : dict
        ``(scenario, controller) -> InputTrace`` for :data:`FIGURE_SET` in the ideal
        setting: U1–U4 at the full control rate, reduced (same runs as ``runs``).
    noise : dict
        ``controller -> {tv_u2_noisy, tv_u2_clean}`` (helix with and without sensor noise).
    claims : list of Claim
        The paper's claims with measured verdicts (:func:`paper_claims`).
    seconds : float
        Wall time of the reproduction [s], after the kernels are compiled or loaded.
    provenance : dict
        :func:`quadbench.files.provenance.provenance` of the run.
    """

    controllers: tuple[str, ...]
    runs: dict[tuple[str, str, str], SimResult] = field(default_factory=dict)
    breaking: dict[tuple[str, str], BreakingPoint] = field(default_factory=dict)
    breaking_alt: dict[tuple[str, str, float], BreakingPoint] = field(default_factory=dict)
    feasibility: dict[str, dict[str, float]] = field(default_factory=dict)
    tracking: dict[str, float] = field(default_factory=dict)
    literal: dict[tuple[str, str], SimResult] = field(default_factory=dict)
    inputs: dict[tuple[str, str], InputTrace] = field(default_factory=dict)
    noise: dict[str, dict[str, float]] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    seconds: float = 0.0
    quick: bool = False
    gains: dict[str, Gains] = field(default_factory=dict)
    fair: list[FairRow] = field(default_factory=list)
    provenance: dict[str, Any] = field(default_factory=dict)

    def breaking_range(self, setting: str, controller: str) -> tuple[float, float]:
        """Interval holding the breaking scale under every tried collapse radius.

        The union of the final bisection brackets at 2 m and at :data:`ALT_RADII`: its
        width is the bisection tolerance plus the sensitivity to the collapse threshold.
        Two controllers whose ranges overlap are indistinguishable.
        """
        bps = [self.breaking[(setting, controller)]] + [
            b for (s, c, _r), b in self.breaking_alt.items() if s == setting and c == controller]
        return (min(b.bracket[0] for b in bps), max(b.bracket[1] for b in bps))

    def rmse_vs_scale(self, setting: str, controller: str) -> list[tuple[float, bool, float]]:
        """Position RMSE against the ramp scale: ``[(scale, collapsed, rmse_pos [m])]``.

        Every simulation already run for this controller and setting: the nominal helix
        (scale 0), the ramp run (:data:`RAMP_SCALE`) and each step of the breaking-point
        searches (the runs that held at 1.5 m also held at 2 m, with the same RMSE), in
        scale order, one entry per scale.
        """
        out: dict[float, tuple[bool, float]] = {}
        for scn, scale in (("paper-nominal", 0.0), ("paper-ramp", RAMP_SCALE)):
            r = self.runs.get((setting, scn, controller))
            if r is not None:
                out[scale] = (r.status.failed, float(r.metrics["rmse_pos"]))
        searches = [self.breaking.get((setting, controller))] + [
            b for (s, c, radius), b in self.breaking_alt.items()
            if s == setting and c == controller and radius < COLLAPSE_RADIUS]
        for b in searches:
            for scale, failed, rmse in (b.samples if b is not None else ()):
                if b is self.breaking.get((setting, controller)) or not failed:
                    out.setdefault(scale, (failed, rmse))
        return [(k, *out[k]) for k in sorted(out)]

    def sensitivity(self, setting: str, controller: str) -> float:
        """Largest change of the breaking scale when the collapse radius changes [-]."""
        s0 = self.breaking[(setting, controller)].scale
        alt = [b.scale for (s, c, _r), b in self.breaking_alt.items()
               if s == setting and c == controller]
        return max((abs(a - s0) for a in alt), default=0.0)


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


def _literal_claim(res: PaperResults) -> Claim:
    p = QuadParams.paper()
    w = p.m * p.g
    force = 9.0 * LITERAL_SCALE
    thrust = math.sqrt(2 * force**2 + (w - force) ** 2)
    lean = math.degrees(math.atan2(math.hypot(force, force), w - force))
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


def _fair(res: PaperResults, tuned: dict[str, Gains], tuning: dict[str, dict[str, Any]],
          tick: Callable[[str], None]) -> list[FairRow]:
    rows = []
    for c in res.controllers:
        g = tuned.get(c)
        metrics: dict[str, tuple[float, float | None]] = {}
        for setting, kw in SETTINGS.items():
            for scn in SCENARIOS:
                d = res.runs[(setting, scn, c)].metrics["rmse_pos"]
                t = None
                if g is not None:
                    tick(f"fair comparison: {setting} {scn} {c}")
                    extra = {"disturbance_scale": RAMP_SCALE} if scn == "paper-ramp" else {}
                    t = simulate(c, scn, gains=g, log_every=0, **kw, **extra).metrics["rmse_pos"]
                metrics[f"rmse_pos {setting} {scn}"] = (d, t)
        bp_t = None
        if g is not None:
            tick(f"fair comparison: breaking point {c}")
            bp_t = breaking_point(c, "paper-ramp", rel_tol=0.05 if res.quick else 0.01,
                                  gains=g, **SETTINGS["ideal"]).scale
        metrics["breaking scale ideal"] = (res.breaking[("ideal", c)].scale, bp_t)
        tick(f"fair comparison: damping {c}")
        damping = (closed_loop_damping(c, res.gains.get(c)),
                   None if g is None else closed_loop_damping(c, g))
        meta = tuning.get(c, {})
        trials = meta.get("trials")
        d_obj = meta.get("default_objective")
        t_obj = meta.get("objective")
        rows.append(FairRow(
            controller=c, default_gains=controller_spec(c).default_gains().as_dict(),
            tuned_gains=None if g is None else g.as_dict(),
            trials=int(trials) if isinstance(trials, int) else None,
            default_objective=float(d_obj) if isinstance(d_obj, int | float) else None,
            tuned_objective=float(t_obj) if isinstance(t_obj, int | float) else None,
            metrics=metrics, tuning=dict(meta), damping=damping,
            breaking_tol=0.05 if res.quick else 0.01))
    return rows


def run_paper(quick: bool = False, progress: Callable[[str], None] | None = None,
              controller_names: tuple[str, ...] | None = None,
              gains: dict[str, Gains] | None = None,
              tuned: dict[str, Gains] | None = None,
              tuning: dict[str, dict[str, Any]] | None = None,
              on_paper_runs: Callable[[PaperResults], None] | None = None) -> PaperResults:
    """Run the reproduction; ``quick`` keeps the paper's three controllers and ``bsc``.

    Parameters
    ----------
    quick : bool
        Fewer controllers, coarser breaking points.
    progress : callable or None
        Called with a short description before each step, ``"phase: detail"`` (a
        progress display may print one line per phase).
    controller_names : tuple of str or None
        Controllers to compare (default: all, or the quick set); the paper's three
        (:data:`PAPER_TRIO`) are always included, since the claims are about them.
    gains : dict or None
        ``{controller: Gains}`` used instead of the defaults everywhere.
    tuned, tuning : dict or None
        Tuned gains (and their tuning records) for the fair-comparison section: every
        controller's default-gain results next to its tuned-gain results.
    on_paper_runs : callable or None
        Called once with the results so far when the ideal setting's paper-scenario runs
        (``runs`` and ``inputs``, what the paper's figures show) are done: the caller may
        start drawing them while the rest is simulated.
    """
    from .._core.kernels import Task, ensure
    from ..files.provenance import provenance

    names = controller_names or (PAPER_TRIO + ("bsc",) if quick else tuple(controllers()))
    names = tuple(dict.fromkeys((*names, *PAPER_TRIO)))
    for c in names:
        controller_spec(c)  # an unknown name is reported before anything runs
    tick = progress or (lambda _msg: None)
    # every kernel the reproduction needs, compiled in parallel processes the first time
    ensure([Task(plant=0), Task(plant=1), *(Task(controller=c) for c in names)], tick)
    t0 = time.perf_counter()  # simulation time: a first run's compilation is not part of it
    chosen = dict(gains or {})
    res = PaperResults(controllers=names, quick=quick, gains=chosen, provenance=provenance())
    rel_tol = 0.05 if quick else 0.01

    def gkw(c: str) -> dict[str, Any]:
        return {"gains": chosen[c]} if c in chosen else {}

    threads = max(1, min(2, os.cpu_count() or 1))
    for setting, kw in SETTINGS.items():
        def scenario_run(job: tuple[str, str], setting: str = setting, kw: dict[str, Any] = kw
                         ) -> tuple[InputTrace | None, SimResult]:
            scn, c = job
            extra: dict[str, Any] = {"disturbance_scale": RAMP_SCALE} if scn == "paper-ramp" \
                else {}
            if setting == "ideal" and c in FIGURE_SET:
                # every control step, for the input envelope; then the usual 10 ms log
                full = simulate(c, scn, log_every=1, **kw, **extra, **gkw(c))
                return input_trace(full), _decimate(full, RUN_LOG_EVERY, scn)
            return None, simulate(c, scn, log_every=RUN_LOG_EVERY, **kw, **extra, **gkw(c))

        # independent runs on two threads (the compiled runs release the GIL), stored in
        # the order of the serial loop
        jobs = [(scn, c) for scn in SCENARIOS for c in names]
        with ThreadPoolExecutor(threads) as pool:
            runs = zip(jobs, pool.map(scenario_run, jobs), strict=True)
            for i, ((scn, c), (trace, run)) in enumerate(runs):
                tick(f"{setting} setting, paper scenarios: {scn} {c} done ({i + 1}/{len(jobs)})")
                if trace is not None:
                    res.inputs[(scn, c)] = trace
                res.runs[(setting, scn, c)] = run
        if setting == "ideal" and on_paper_runs is not None:
            on_paper_runs(res)
        tilt = setting_tilt(setting)
        physical = kw["actuators"] == "physical"
        res.feasibility[setting] = feasibility_bound(QuadParams.paper(), tilt,
                                                     thrust_limit=physical)
        setup = prepare(names[0], "paper-ramp", **kw)
        res.tracking[setting] = tracking_bound(
            QuadParams.from_array(setup.p_plant), tilt, setup.reference(setup.grid(10)),
            setup.disturbance(setup.grid(10))[:, 0:3],
            kt=float(QuadParams.from_array(setup.p_plant).kt), thrust_limit=physical)
        # one job per controller: its searches with the smaller collapse radii first, so
        # the larger ones take the runs that held from them (the same runs, see
        # breaking_point); the jobs are independent and the compiled runs release the GIL:
        # two threads (same results, in the same order, as one after the other)
        def search(c: str, kw: dict[str, Any] = kw) -> dict[float, Any]:
            shared: dict[float, list[tuple[float, float]]] = {}
            return {r: breaking_point(c, "paper-ramp", rel_tol=rel_tol, collapse_radius=r,
                                      shared=shared, **kw, **gkw(c))
                    for r in sorted((COLLAPSE_RADIUS, *ALT_RADII))}

        with ThreadPoolExecutor(threads) as pool:
            found_all = zip(names, pool.map(search, names), strict=True)
            for i, (c, found) in enumerate(found_all):
                tick(f"{setting} setting, breaking points: {c} done ({i + 1}/{len(names)})")
                res.breaking[(setting, c)] = found[COLLAPSE_RADIUS]
                for r in ALT_RADII:
                    res.breaking_alt[(setting, c, r)] = found[r]
        for i, c in enumerate(names):
            tick(f"{setting} setting, literal 9 N ramp: {c} ({i + 1}/{len(names)})")
            res.literal[(setting, c)] = simulate(c, "paper-ramp", disturbance_scale=LITERAL_SCALE,
                                                 log_every=LITERAL_LOG_EVERY, **kw, **gkw(c))
    for c in PAPER_TRIO + ("bsc",):
        if c in names:
            tick(f"sensor noise: {c}")
            noisy = simulate(c, "helix-noise", log_every=0, **gkw(c))
            clean = simulate(c, "paper-nominal", log_every=0, **gkw(c))
            res.noise[c] = {"tv_u2_noisy": noisy.metrics["tv_u2"],
                            "tv_u2_clean": clean.metrics["tv_u2"]}
    res.claims = paper_claims(res)
    if tuned is not None:
        res.fair = _fair(res, tuned, tuning or {}, tick)
    res.seconds = time.perf_counter() - t0
    return res
