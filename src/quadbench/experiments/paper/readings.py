"""What the reproduction's numbers mean: computed sentences that explain them.

A referee asks why a number looks as it does before accepting a verdict built on it. Each
function here reads :class:`~.results.PaperResults` and returns a sentence computed from
it: which of the two breaking scales (tube exit or loss of control, docs/model.md §8.3) a
law's breaking point is (:func:`breaking_reading`), what a switching law does when the
disturbance exceeds its switching gain, why se3's yaw moves under the ramp, what the
start-up transient is, where the chattering sits in frequency. :func:`readings` collects
them for the report.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ...control.pd import PDGains
from ...control.registry import controller_spec
from ...control.smc import SMCGains
from ...disturbances import PaperRamp
from ...layout import R_P, R_PSI, R_V, X_PHI, X_PSI, X_THETA, X_X, X_Y, X_Z
from ...params import QuadParams
from ...scenarios import scenario
from ..breaking import BreakingPoint
from .claims import fmt
from .results import (
    COLLAPSE_RADIUS,
    LOSS_RADIUS,
    RAMP_SCALE,
    SETTINGS,
    PaperResults,
    real_tilt_deg,
    setting_tilt,
)

__all__ = ["BreakingReading", "breaking_reading", "chattering_reading", "initial_conditions",
           "literal_tilt_reading", "readings",
           "se3_yaw_reading", "startup_reading", "switching_reading", "yaw_of_lee_attitude"]

CHATTER_BAND = 5.0
"""Frequencies above this carry the chattering [Hz]: the helix and the closed loops of the
paper's gains live below it."""


class BreakingReading(NamedTuple):
    """Which breaking scale a law's bar shows, and the computed sentence saying why."""

    kind: str
    """``tube exit`` (a steady offset reaches the radius), ``loss of control`` (the force
    cannot be held: the same scale at every radius) or ``none`` (no collapse found)."""
    sentence: str


def _overlap(a: tuple[float, float], b: tuple[float, float]) -> bool:
    return a[0] <= b[1] and b[0] <= a[1]


def _pd_offset(res: PaperResults, c: str) -> str:
    """Return the PD law's predicted offset per unit scale, F/(m kp) per axis (or "")."""
    spec = controller_spec(c)
    if not issubclass(spec.gains_type, PDGains):
        return ""
    g = (res.gains.get(c) or spec.default_gains()).as_dict()
    f = _paper_ramp().limit / QuadParams.paper().m  # force per axis per unit scale / m
    pred = f * math.sqrt(2 / g["kp_xy"] ** 2 + 1 / g["kp_z"] ** 2)
    return (f" (a PD law's offset F/(m kp) on each axis: ‖(9, 9, 9)/(m kp)‖ = "
            f"{fmt(pred, 3)} m per unit scale with kp_xy = {g['kp_xy']:g}, "
            f"kp_z = {g['kp_z']:g} 1/s²)")


def breaking_reading(res: PaperResults, setting: str, c: str) -> BreakingReading:
    """Say which breaking scale ``c``'s tube-exit breaking point is, from the searches.

    The tube-exit scale at the collapse radii 1.5, 2 and 3 m and the loss-of-control
    scale (radius :data:`~.results.LOSS_RADIUS`) decide it: a scale proportional to the
    radius is a steady offset that grows with the force (``S/R`` the same at every radius
    within the brackets); a scale that is the same at every radius and equals the
    loss-of-control scale is a loss of control.
    """
    tube = res.by_radius(setting, c)
    loss = res.loss.get((setting, c))
    bound = res.feasibility[setting]["s_max"]
    b2 = tube[COLLAPSE_RADIUS]
    radii = list(tube)
    scales = ", ".join(f"{fmt(b.scale, 4)}" for b in tube.values())
    at = ", ".join(f"{r:g}" for r in radii)
    if not math.isfinite(b2.scale):
        return BreakingReading("none", f"{c} does not leave the {COLLAPSE_RADIUS:g} m tube up "
                                       f"to scale {fmt(b2.bracket[0], 4)}")

    def loss_text(b: BreakingPoint | None) -> str:
        if b is None:
            return ""
        if not math.isfinite(b.scale):
            return f"; it does not lose control up to scale {fmt(b.bracket[0], 4)}"
        rel = b.scale / bound
        where = (f"within 2 % of the feasibility bound {fmt(bound, 4)}"
                 if b.bracket[0] <= bound * 1.02 and b.bracket[1] >= bound * 0.98 else
                 f"{fmt(rel, 3)}× the feasibility bound {fmt(bound, 4)}")
        return (f"; it loses control (leaves the {LOSS_RADIUS:g} m tube) at scale "
                f"{fmt(b.scale, 4)} [{fmt(b.bracket[0], 4)}, {fmt(b.bracket[1], 4)}], {where}")

    finite = all(math.isfinite(b.scale) for b in tube.values())
    per_r = [(b.bracket[0] / r, b.bracket[1] / r) for r, b in tube.items()]
    proportional = finite and max(lo for lo, _ in per_r) <= min(hi for _, hi in per_r) \
        and tube[radii[0]].bracket[1] < tube[radii[-1]].bracket[0]
    same = max(b.bracket[0] for b in tube.values()) <= min(b.bracket[1] for b in tube.values())
    if loss is not None and same and _overlap(b2.bracket, loss.bracket):
        return BreakingReading(
            "loss of control",
            f"{c} leaves the tube when it loses control: its breaking scale is the same at "
            f"every radius ({scales} at {at} m) and at {LOSS_RADIUS:g} m" + loss_text(loss))
    if proportional:
        ratio = ", ".join(f"{fmt(b.scale / r, 4)}" for r, b in tube.items())
        per_unit = COLLAPSE_RADIUS / b2.scale
        return BreakingReading(
            "tube exit",
            f"{c}'s breaking scale is proportional to the radius (S/R = {ratio} per m at "
            f"{at} m): its steady offset grows in proportion to the force, "
            f"{fmt(per_unit, 3)} m per unit scale{_pd_offset(res, c)}, and reaches the radius "
            f"long before it loses control" + loss_text(loss))
    grows = finite and tube[radii[0]].bracket[1] < tube[radii[-1]].bracket[0]
    how = ("grows with the radius but not in proportion to it" if grows else
           "depends on the radius" if not same else "is the same at every radius")
    below = ""
    if loss is not None and math.isfinite(loss.scale):
        below = (f": its error under the force reaches the {COLLAPSE_RADIUS:g} m tube "
                 f"{fmt(100 * (1 - b2.scale / loss.scale), 2)} % below the scale at which it "
                 f"loses control")
    return BreakingReading(
        "tube exit", f"{c}'s breaking scale {how} ({scales} at {at} m){below}"
        + loss_text(loss))


def _paper_ramp() -> PaperRamp:
    (ramp,) = [d for d in scenario("paper-ramp").disturbances if isinstance(d, PaperRamp)]
    return ramp


def switching_reading(res: PaperResults, setting: str, c: str) -> str | None:
    """Say what ``c``'s sign switching does under the ramp, when it is a sliding-mode law.

    A reaching law ``ṡ = −K sign(s) − η s`` rejects a matched disturbance only while
    ``K`` exceeds it (in acceleration units); above, the surface is never reached and the
    sliding variable settles at ``s = (a − K)/η``, an error ``(a − K)/(η λ)``, and the
    sign stops switching. ``None`` for a law that is not one.
    """
    spec = controller_spec(c)
    if not issubclass(spec.gains_type, SMCGains):
        return None
    g = res.gains.get(c) or spec.default_gains()
    gd = g.as_dict()
    p = QuadParams.paper()
    ramp = _paper_ramp()
    a = ramp.limit * RAMP_SCALE / p.m  # the ramp's acceleration per axis at its cap [m/s²]
    k_xy, k_z = gd["k_xy"], gd["k_z"]
    run = res.runs.get((setting, "paper-ramp", c))
    if run is None:
        return None
    if a <= min(k_xy, k_z):
        return (f"{c}'s switching gains (k_xy = {k_xy:g}, k_z = {k_z:g} m/s²) exceed the "
                f"ramp's acceleration {fmt(a, 3)} m/s² at scale {RAMP_SCALE:g}: its surfaces "
                f"are reached and the ramp is rejected by the switching")
    pred_z = (a - k_z) / (gd["eta_z"] * gd["lam_z"]) if a > k_z else 0.0
    meas_z = run.metrics["sse_z"]
    s_eq = min(k_xy, k_z) * p.m / ramp.limit
    text = (f"the ramp's acceleration F/m = {fmt(a, 3)} m/s² per axis at scale {RAMP_SCALE:g} "
            f"({setting} setting) exceeds {c}'s switching gains (k_xy = {k_xy:g}, "
            f"k_z = {k_z:g} m/s²; they equal it at scale {fmt(s_eq, 3)}): its position "
            f"surfaces s = ė + λe are never reached, the reaching law −K sign(s) − η s "
            f"balances the force at s = (a − K)/η, and the error settles at (a − K)/(η λ) = "
            f"{fmt(pred_z, 4)} m in z (measured steady |e_z| {fmt(meas_z, 4)} m)")
    trace = res.inputs.get(("paper-ramp", c)) if setting == "ideal" else None
    if trace is not None and trace.t.size:
        band = trace.high[:, 1] - trace.low[:, 1]
        early = band[trace.t < ramp.t0]
        ref = float(np.median(early)) if early.size else 0.0
        if ref > 0:
            late = np.nonzero(band > 0.5 * ref)[0]
            stop = float(trace.t[late[-1]]) if late.size else float(trace.t[0])
            # the ramp's acceleration grows at rate·S/m from t0 and passes K at t_k
            t_k = ramp.t0 + min(k_xy, k_z) * p.m / (ramp.rate * RAMP_SCALE)
            if stop < trace.t[-1] - 2 * trace.window:
                text += (f"; the sign then stops switching: U2's band of {fmt(ref, 3)} N "
                         f"(median before the onset at {fmt(ramp.t0, 3)} s) ends at "
                         f"t ≈ {fmt(stop, 3)} s, "
                         f"as the ramp's acceleration passes the switching gain (at "
                         f"t = {fmt(t_k, 4)} s)")
            else:
                text += f"; U2 keeps switching to the end (band {fmt(ref, 3)} N)"
    return text


def yaw_of_lee_attitude(b3: np.ndarray, psi_d: float) -> float:
    """Z-Y-X yaw [rad] of the attitude SE(3) control builds from ``b3`` and ``ψd``.

    Lee et al. (2010) take b2 = b3 × b1c/‖·‖ with b1c = (cos ψd, sin ψd, 0) and
    b1 = b2 × b3: b1 lies in the plane of b1c and b3, which keeps b1's heading at ψd only
    when b3 is vertical. The Z-Y-X yaw of that attitude is ``atan2(b1_y, b1_x)``.
    """
    b1c = np.array([math.cos(psi_d), math.sin(psi_d), 0.0])
    b3 = np.asarray(b3, dtype=float) / np.linalg.norm(b3)
    b2 = np.cross(b3, b1c)
    b2 /= np.linalg.norm(b2)
    b1 = np.cross(b2, b3)
    return math.atan2(b1[1], b1[0])


def _body_z(phi: float, theta: float, psi: float) -> np.ndarray:
    # third column of Rz(ψ) Ry(θ) Rx(φ)
    c, s = math.cos, math.sin
    return np.array([c(psi) * s(theta) * c(phi) + s(psi) * s(phi),
                     s(psi) * s(theta) * c(phi) - c(psi) * s(phi),
                     c(theta) * c(phi)])


def se3_yaw_reading(res: PaperResults, setting: str, c: str = "se3") -> str | None:
    """Explain ``se3``'s yaw under the ramp from its attitude construction (or None)."""
    run = res.runs.get((setting, "paper-ramp", c))
    if run is None or run.t.size == 0 or run.status.failed:
        return None
    x = run.x[-1]
    psi_d = float(run.ref[-1, R_PSI])
    b3 = _body_z(float(x[X_PHI]), float(x[X_THETA]), float(x[X_PSI]))
    pred = math.degrees(yaw_of_lee_attitude(b3, psi_d))
    meas = math.degrees(float(x[X_PSI]) - psi_d)
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, b3[2]))))
    return (f"{c} builds its attitude as Lee et al. (b2 = b3 × b1c, b1 = b2 × b3 with "
            f"b1c = (cos ψd, sin ψd, 0)), which holds b1 in the plane of b1c and b3, not the "
            f"Z-Y-X yaw ψ; leaning {fmt(tilt, 3)}° to hold the ramp force ({setting} setting, "
            f"b3 = ({fmt(b3[0], 3)}, {fmt(b3[1], 3)}, {fmt(b3[2], 3)}) at the end), that "
            f"attitude's yaw is ψ = {fmt(pred, 3)}°; the measured final yaw error ψ − ψd is "
            f"{fmt(meas, 3)}° (RMSE {fmt(math.degrees(run.metrics['rmse_psi']), 3)}°): a "
            f"property of the law's heading convention, not a loss of yaw control")


def initial_conditions(scn: str = "paper-nominal") -> str:
    """Describe the runs' initial state and the reference's start, from the scenario."""
    r0 = scenario(scn).trajectory.sample(np.zeros(1))[0]
    p0 = ", ".join(f"{v:g}" for v in np.round(r0[R_P:R_P + 3], 9) + 0.0)
    v0 = r0[R_V:R_V + 3]
    return (f"every run starts at rest and level on the reference's start point ({p0}) m "
            f"with ψ = {math.degrees(r0[R_PSI]):g}°, while the reference already moves at "
            f"{fmt(float(np.linalg.norm(v0[:2])), 3)} m/s horizontally and "
            f"{fmt(float(v0[2]), 3)} m/s vertically")


def startup_reading(res: PaperResults, setting: str = "ideal") -> str | None:
    """Say what the start-up transient is, from the nominal runs."""
    runs = {c: res.runs[(setting, "paper-nominal", c)] for c in res.controllers
            if (setting, "paper-nominal", c) in res.runs}
    if not runs:
        return None
    peak = {c: r.metrics["max_err_pos"] for c, r in runs.items()}
    settled = {c: r.metrics.get("max_err_pos_settled", math.nan) for c, r in runs.items()}
    when = {}
    for c, r in runs.items():
        if r.t.size:
            e = np.linalg.norm(r.ref[:, 0:3] - r.x[:, [X_X, X_Y, X_Z]], axis=1)
            when[c] = float(r.t[int(np.argmax(e))])
    # a law's largest error is its start-up transient when nothing after the first 5 s
    # comes close to it
    start = [c for c in runs if math.isfinite(settled[c]) and settled[c] < peak[c]]
    later = [c for c in runs if c not in start]
    text = f"{initial_conditions()}: "
    if start:
        ts = [when[c] for c in start if c in when]
        text += (f"for {len(start)} of {len(runs)} laws the largest error of the nominal helix "
                 f"({setting} setting) is this start-up transient, max ‖e_pos‖ "
                 f"{fmt(min(peak[c] for c in start), 3)}–{fmt(max(peak[c] for c in start), 3)} m"
                 + (f" at t = {fmt(min(ts), 2)}–{fmt(max(ts), 2)} s" if ts else "")
                 + f", against {fmt(min(settled[c] for c in start), 3)}–"
                   f"{fmt(max(settled[c] for c in start), 3)} m after the first 5 s")
    if later:
        text += ("; " if start else "") + "the largest error comes later for " + ", ".join(
            f"{c} ({fmt(peak[c], 3)} m"
            + (f" at t = {fmt(when[c], 3)} s" if c in when else "") + ")" for c in later)
    return text


def chattering_reading(res: PaperResults, scn: str = "paper-nominal") -> str | None:
    """Say where each law's U2 has its strongest component above :data:`CHATTER_BAND`."""
    parts = []
    for (s, c), tr in res.inputs.items():
        if s != scn or tr.freq.size == 0:
            continue
        hi = tr.freq > CHATTER_BAND
        if not hi.any():
            continue
        k = int(np.argmax(np.where(hi, tr.amp[:, 1], -1.0)))
        parts.append((c, float(tr.freq[k]), float(tr.amp[k, 1])))
    if not parts:
        return None
    parts.sort(key=lambda p: -p[2])
    return (f"strongest component of U2 above {CHATTER_BAND:g} Hz ({scn}, ideal setting, "
            f"1 Hz bins): " + "; ".join(f"{c} {fmt(a, 3)} N at {fmt(f, 4)} Hz"
                                        for c, f, a in parts))


def literal_tilt_reading(res: PaperResults) -> str | None:
    """Say why a literal run's real tilt exceeds the ideal setting's cone."""
    cone = math.degrees(setting_tilt("ideal"))
    over = []
    for (s, c), r in res.literal.items():
        if s != "ideal" or r.t.size == 0:
            continue
        tilt = real_tilt_deg(r)
        k = int(np.argmax(tilt))
        if tilt[k] > cone + 0.05:  # past the cone by more than the figures' rounding
            before = (r.collapse_time - float(r.t[k])) if r.collapse_time is not None \
                else math.nan
            over.append((c, float(tilt[k]), before))
    if not over:
        return None
    return (f"in the ideal setting the real tilt passes the {cone:g}° cone in "
            + ", ".join(f"{c} ({fmt(t, 3)}°, {fmt(b, 2)} s before it leaves the tube)"
                        for c, t, b in over)
            + ": the cone limits the attitude a law commands, not the attitude itself, which "
              "overshoots it while the vehicle falls out of the tube (a run stops when it "
              "leaves the tube, or when |φ| or |θ| reaches 90°)")


def readings(res: PaperResults) -> list[str]:
    """Every computed explanation the report shows under "What the numbers mean"."""
    out: list[str] = []
    s = startup_reading(res)
    if s:
        out.append(s)
    for setting in SETTINGS:
        for c in res.controllers:
            for text in (switching_reading(res, setting, c),
                         se3_yaw_reading(res, setting, c) if c == "se3" else None):
                if text:
                    out.append(text)
    for scn in ("paper-nominal", "paper-ramp"):
        t = chattering_reading(res, scn)
        if t:
            out.append(t)
    t = literal_tilt_reading(res)
    if t:
        out.append(t)
    return out
