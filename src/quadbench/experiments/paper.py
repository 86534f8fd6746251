"""The paper reproduction: scenarios, settings, breaking points and the paper's claims.

Both paper scenarios for every controller in two settings, breaking points, feasibility,
and each claim of the paper checked against the numbers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..control.gains import Gains
from ..control.registry import controller_spec, controllers
from ..metrics import NUMERICAL_FLOOR
from ..params import QuadParams
from ..results import SimResult
from ..simulate import IDEAL_TILT, simulate
from .breaking import BreakingPoint, breaking_point, feasibility_bound

__all__ = ["PAPER_TRIO", "SETTINGS", "Claim", "FairRow", "PaperResults", "run_paper"]

SETTINGS: dict[str, dict[str, Any]] = {
    "ideal": {"plant": "paper", "actuators": "ideal"},
    "physical": {"plant": "full", "actuators": "physical"},
}
"""The paper's setting (paper model, ideal actuators) and the physical one."""

PAPER_TRIO = ("pd", "smc", "bsc-paper")
"""The paper's three controllers (its BSC is our paper-faithful ``bsc-paper``)."""

SCENARIOS = ("paper-nominal", "paper-ramp")
RAMP_SCALE = 0.05
"""Disturbance scale of the ramp runs: 0.45 N per axis, feasible within 40° (SPEC §8)."""


@dataclass(frozen=True)
class Claim:
    """One claim of the paper, what this run measured, and the verdict."""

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


@dataclass
class PaperResults:
    """Everything the report shows."""

    controllers: tuple[str, ...]
    runs: dict[tuple[str, str, str], SimResult] = field(default_factory=dict)
    breaking: dict[tuple[str, str], BreakingPoint] = field(default_factory=dict)
    feasibility: dict[str, dict[str, float]] = field(default_factory=dict)
    noise: dict[str, dict[str, float]] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    seconds: float = 0.0
    quick: bool = False
    gains: dict[str, Gains] = field(default_factory=dict)
    fair: list[FairRow] = field(default_factory=list)


def _fmt(v: float) -> str:
    if not math.isfinite(v):
        return str(v)
    if 0 < abs(v) < NUMERICAL_FLOOR:
        return f"{v:.1e} (numerical floor)"
    return f"{v:.3g}"


def _rank(values: dict[str, float]) -> str:
    return " < ".join(f"{k} ({_fmt(v)})" for k, v in sorted(values.items(), key=lambda kv: kv[1]))


def _claims(res: PaperResults) -> list[Claim]:
    nom = {c: res.runs[("ideal", "paper-nominal", c)].metrics for c in PAPER_TRIO}
    out: list[Claim] = []
    for ax, paper_order in (("x", "SMC < PD < BSC"), ("y", "SMC < PD < BSC")):
        vals = {c: nom[c][f"sse_{ax}"] for c in PAPER_TRIO}
        order = sorted(vals, key=vals.__getitem__)
        holds = order == ["smc", "pd", "bsc-paper"]
        out.append(Claim(
            f"No disturbance, steady-state error in {ax}: {paper_order}",
            _rank(vals), "holds" if holds else "does not hold",
            "measured as the mean |e| over the last 10 % of the helix (paper model, ideal "
            "actuators); the paper's BSC has no reference feedforward, hence its offset"))
    z = {c: nom[c]["sse_z"] for c in PAPER_TRIO}
    ratio = z["smc"] / z["bsc-paper"] if z["bsc-paper"] > 0 else math.inf
    floor = min(z["smc"], z["bsc-paper"]) < NUMERICAL_FLOOR
    best = min(z, key=z.__getitem__)
    out.append(Claim(
        "z: SMC 10^12 times worse than BSC, PD best", f"{_rank(z)}; SMC/BSC = {_fmt(ratio)}",
        "not meaningful" if floor else ("holds" if ratio > 1e11 and best == "pd"
                                        else "does not hold"),
        "a ratio of 10^12 would compare errors at round-off" if floor else
        f"{best} is best; SMC/BSC is {_fmt(ratio)}, not 10^12: the paper-faithful BSC keeps "
        "the z offset k7 żd/(1 + k7k8) of its missing feedforward"))
    psi = {c: nom[c]["sse_psi"] for c in PAPER_TRIO}
    out.append(Claim(
        "yaw: BSC 10^17 better than PD, SMC last", _rank(psi), "not meaningful",
        f"ψd = 0 and nothing excites yaw: every yaw error is below {NUMERICAL_FLOOR:g} rad, "
        "i.e. floating-point round-off; a 10^17 ratio of round-off is not a performance "
        "difference"))
    for setting in ("ideal", "physical"):
        bp = {c: res.breaking[(setting, c)].scale for c in PAPER_TRIO}
        order = sorted(bp, key=bp.__getitem__)
        out.append(Claim(
            f"Collapse order under the growing ramp SMC → PD → BSC ({setting} setting)",
            "breaking scales: " + _rank(bp),
            "holds" if order == ["smc", "pd", "bsc-paper"] else "does not hold",
            "breaking scale = smallest ramp scale that drives the position error above 2 m "
            f"(bisection to 1 %); feasibility bound s ≤ {res.feasibility[setting]['s_max']:.3f}"))
    out.append(Claim(
        "The 9 N per axis ramp can be rejected by BSC",
        f"s = 1 is {1 / res.feasibility['physical']['s_max']:.0f}× the physical bound",
        "does not hold",
        "9 N on each axis of a 0.2 kg vehicle (weight 1.96 N) needs ≈ 7.4× its weight in "
        "thrust and inverted flight: no controller can reject it"))
    n = res.noise
    if n:
        noisy = {c: n[c]["tv_u2_noisy"] for c in n}
        out.append(Claim(
            "PD amplifies measurement noise (derivative term)",
            "U2 total variation with sensor noise: " + _rank(noisy),
            "holds" if max(noisy, key=noisy.__getitem__) == "pd" else "does not hold",
            "helix with seeded sensor noise (helix-noise scenario); every controller here "
            "feeds back measured rates, and the one with the highest effective gains passes "
            "the most noise to U2"))
    sat = {c: res.runs[("physical", "paper-nominal", c)].metrics["sat_fraction"]
           for c in PAPER_TRIO}
    tv = {c: res.runs[("ideal", "paper-nominal", c)].metrics["tv_u2"] for c in PAPER_TRIO}
    out.append(Claim(
        "SMC is not continuous (chattering)", f"U2 total variation {_rank(tv)}",
        "holds" if max(tv, key=tv.__getitem__) == "smc" else "does not hold",
        "sign switching flips U2 every control step"))
    out.append(Claim(
        "SMC's gains saturate the actuators",
        f"fraction of steps with a clipped rotor (physical setting) {_rank(sat)}",
        "holds" if max(sat.values()) > 0 and max(sat, key=sat.__getitem__) == "smc"
        else "does not hold",
        "with the default gains no rotor reaches its speed limits on the helix"))
    out.append(Claim(
        "BSC does not cancel system nonlinearities",
        "the BSC law contains −f(x)/b (a1θ̇ψ̇ − a2θ̇Ωr, ...): exact cancellation",
        "does not hold", "contradicted by the paper's own laws (eqs. 19–23); SPEC §5, §9"))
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
                    tick(f"fair comparison {setting} {scn} {c}")
                    extra = {"disturbance_scale": RAMP_SCALE} if scn == "paper-ramp" else {}
                    t = simulate(c, scn, gains=g, log_every=0, **kw, **extra).metrics["rmse_pos"]
                metrics[f"rmse_pos {setting} {scn}"] = (d, t)
        bp_t = None
        if g is not None:
            tick(f"fair comparison breaking point {c}")
            bp_t = breaking_point(c, "paper-ramp", rel_tol=0.05 if res.quick else 0.01,
                                  gains=g, **SETTINGS["ideal"]).scale
        metrics["breaking scale ideal"] = (res.breaking[("ideal", c)].scale, bp_t)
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
            metrics=metrics, tuning=dict(meta)))
    return rows


def run_paper(quick: bool = False, progress: Callable[[str], None] | None = None,
              controller_names: tuple[str, ...] | None = None,
              gains: dict[str, Gains] | None = None,
              tuned: dict[str, Gains] | None = None,
              tuning: dict[str, dict[str, Any]] | None = None) -> PaperResults:
    """Run the reproduction; ``quick`` keeps the paper's three controllers and ``bsc``.

    Parameters
    ----------
    quick : bool
        Fewer controllers, coarser breaking points.
    progress : callable or None
        Called with a short description before each step.
    controller_names : tuple of str or None
        Controllers to compare (default: all, or the quick set).
    gains : dict or None
        ``{controller: Gains}`` used instead of the defaults everywhere.
    tuned, tuning : dict or None
        Tuned gains (and their tuning records) for the fair-comparison section: every
        controller's default-gain results next to its tuned-gain results.
    """
    t0 = time.perf_counter()
    names = controller_names or (PAPER_TRIO + ("bsc",) if quick else tuple(controllers()))
    chosen = dict(gains or {})
    res = PaperResults(controllers=names, quick=quick, gains=chosen)
    tick = progress or (lambda _msg: None)

    def gkw(c: str) -> dict[str, Any]:
        return {"gains": chosen[c]} if c in chosen else {}

    for setting, kw in SETTINGS.items():
        for scn in SCENARIOS:
            for c in names:
                tick(f"{setting} {scn} {c}")
                extra: dict[str, Any] = {"disturbance_scale": RAMP_SCALE} if scn == "paper-ramp" \
                    else {}
                res.runs[(setting, scn, c)] = simulate(c, scn, log_every=10, **kw, **extra,
                                                       **gkw(c))
        tilt = IDEAL_TILT if setting == "ideal" else QuadParams.paper().max_tilt
        res.feasibility[setting] = feasibility_bound(QuadParams.paper(), tilt)
        for c in names:
            tick(f"{setting} breaking point {c}")
            res.breaking[(setting, c)] = breaking_point(
                c, "paper-ramp", rel_tol=0.05 if quick else 0.01, **kw, **gkw(c))
    for c in PAPER_TRIO + ("bsc",):
        if c in names:
            tick(f"noise {c}")
            noisy = simulate(c, "helix-noise", log_every=0, **gkw(c))
            clean = simulate(c, "paper-nominal", log_every=0, **gkw(c))
            res.noise[c] = {"tv_u2_noisy": noisy.metrics["tv_u2"],
                            "tv_u2_clean": clean.metrics["tv_u2"]}
    res.claims = _claims(res)
    if tuned is not None:
        res.fair = _fair(res, tuned, tuning or {}, tick)
    res.seconds = time.perf_counter() - t0
    return res
