"""The paper reproduction's results model: its definitions, data classes and derived values.

What a reproduction holds (:class:`PaperResults`) and what defines it: the two settings,
the paper's controllers, the scales and collapse radii, the input traces (U1–U4 at the
full control rate, reduced for plotting), the claims (:class:`Claim`) and the fair
comparison (:class:`FairRow`). Nothing here simulates (that is :mod:`.run`) or writes the
claims' sentences (that is :mod:`.claims`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...control.gains import Gains
from ...params import QuadParams
from ...results import SimResult
from ...sim import IDEAL_TILT
from ..breaking import BreakingPoint
from ..damping import LOW_DAMPING, Damping

__all__ = [
    "ALT_RADII", "COLLAPSE_RADIUS", "FIGURE_SET", "INPUT_WINDOW", "LITERAL_LOG_EVERY",
    "LITERAL_SCALE", "LOSS_RADIUS", "NOISE_SCENARIO", "NOISE_SEEDS", "PAPER_TRIO",
    "RAMP_SCALE", "RUN_LOG_EVERY", "SCENARIOS", "SETTINGS", "SPECTRUM_SEGMENT", "ZOOM",
    "Claim", "FairRow", "InputTrace", "PaperResults", "amplitude_spectrum", "input_trace",
    "noise_spec", "real_tilt_deg", "setting_tilt",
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
"""The paper's two scenarios: the helix without and with the ramp force."""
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

LOSS_RADIUS = 20.0
"""Collapse radius of the loss-of-control search [m] (docs/model.md §8.3): ten times the
tube. A law without integral action holds a steady offset that grows with the force and
leaves the 2 m tube long before it loses control; a run that leaves a 20 m tube has an
error that keeps growing (the force cannot be held), not a steady offset."""

SPECTRUM_SEGMENT = 1000
"""Control steps per segment of the inputs' amplitude spectrum (1 s at 1 kHz: 1 Hz bins)."""

LITERAL_SCALE = 1.0
"""The paper's literal ramp: 9 N/s from t = 10 s, capped at 9 N on each axis."""

LITERAL_LOG_EVERY = 5
"""Control steps between log rows of the literal runs (5 ms): enough to plot the first
second after the onset, where every controller collapses."""


def setting_tilt(setting: str) -> float:
    """Tilt cone of a setting [rad]: 80° (ideal) or the paper vehicle's ``max_tilt``."""
    return IDEAL_TILT if setting == "ideal" else QuadParams.paper().max_tilt


NOISE_SCENARIO = "helix-noise"
"""The scenario of the measurement-noise claim: the paper helix with seeded sensor noise."""
NOISE_SEEDS = (0, 1, 2, 3, 4)
"""Seeds of the noise claim's runs: its comparison must hold for every one of them."""

_STATE_NAMES = (("φ", "rad"), ("φ̇", "rad/s"), ("θ", "rad"), ("θ̇", "rad/s"), ("ψ", "rad"),
                ("ψ̇", "rad/s"), ("z", "m"), ("ż", "m/s"), ("x", "m"), ("ẋ", "m/s"),
                ("y", "m"), ("ẏ", "m/s"))


def noise_spec(scn: str = NOISE_SCENARIO) -> list[dict[str, Any]]:
    """Return the measurement noise of scenario ``scn``: one entry per state a law reads.

    The noise is white and Gaussian, drawn independently per state at every control step
    from the run's seeded generator, and added to the state a law reads (the plant and
    the metrics use the true state). Returns ``[{"state", "std", "unit"}]`` in the paper's
    state order (standard deviation in SI units).
    """
    from ...scenarios import scenario

    std = scenario(scn).noise_std
    return [{"state": n, "std": float(v), "unit": u}
            for (n, u), v in zip(_STATE_NAMES, std, strict=True)]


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
    freq : ndarray (k,)
        Frequencies of the amplitude spectrum [Hz] (:func:`amplitude_spectrum`).
    amp : ndarray (k, 4)
        Amplitude spectrum of U1–U4 at the full control rate [N, N, N, N·m].
    """

    t: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    zoom_t: np.ndarray
    zoom_u: np.ndarray
    window: float
    freq: np.ndarray = field(default_factory=lambda: np.zeros(0))
    amp: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))


def amplitude_spectrum(u: np.ndarray, step: float, segment: int = SPECTRUM_SEGMENT
                       ) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of sampled signals, averaged over segments (Welch).

    Each segment of ``segment`` samples has its mean removed and a periodic Hann window
    applied (no leakage past the neighbouring bins for a tone on a bin);
    the amplitudes are scaled so that a sinusoid of amplitude A that fits the segment reads
    A at its frequency, and averaged over the segments as an RMS (the power average).

    Parameters
    ----------
    u : ndarray (n, m)
        Signals sampled every ``step`` seconds (one per column).
    step : float
        Sampling period [s].
    segment : int
        Samples per segment (frequency resolution 1/(segment·step) Hz).

    Returns
    -------
    freq : ndarray (segment // 2 + 1,)
        Frequencies [Hz], from 0 to the Nyquist frequency.
    amp : ndarray (segment // 2 + 1, m)
        Amplitude per frequency, in the unit of ``u``.
    """
    u = np.asarray(u, dtype=float)
    k = u.shape[0] // segment
    freq = np.fft.rfftfreq(segment, step)
    if k == 0:
        return freq, np.full((freq.size, u.shape[1]), np.nan)
    seg = u[:k * segment].reshape(k, segment, u.shape[1])
    seg = seg - seg.mean(axis=1, keepdims=True)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(segment) / segment)  # periodic Hann
    spec = np.abs(np.fft.rfft(seg * w[None, :, None], axis=1)) * (2.0 / w.sum())
    return freq, np.sqrt(np.mean(spec**2, axis=0))


def input_trace(res: SimResult, window: int = INPUT_WINDOW,
                zoom: tuple[float, float] = ZOOM) -> InputTrace:
    """Reduce a run logged at every control step to an :class:`InputTrace`."""
    n = res.t.size // window
    u = res.u[:n * window].reshape(n, window, 4)
    t = res.t[:n * window].reshape(n, window).mean(axis=1)
    sel = (res.t >= zoom[0]) & (res.t <= zoom[1])
    step = float(res.t[1] - res.t[0]) if res.t.size > 1 else 0.0
    freq, amp = amplitude_spectrum(res.u, step) if step > 0 else (np.zeros(0), np.zeros((0, 4)))
    return InputTrace(t=t, mean=u.mean(axis=1), low=u.min(axis=1), high=u.max(axis=1),
                      zoom_t=res.t[sel], zoom_u=res.u[sel], window=window * step,
                      freq=freq, amp=amp)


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
        from .claims import fmt  # the claims' number format (claims imports this module)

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
    loss : dict
        ``(setting, controller) -> BreakingPoint`` of the loss-of-control search: the same
        search with the collapse radius :data:`LOSS_RADIUS` (docs/model.md §8.3).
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
        ``controller -> {tv_u2_noisy, tv_u2_clean, tv_u2_noisy_seeds}``: U2's total
        variation on the helix with sensor noise (seed 0, and each of :data:`NOISE_SEEDS`)
        and without.
    noise_runs : dict
        ``controller -> SimResult`` of the ``helix-noise`` run with seed 0 (metrics only).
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
    loss: dict[tuple[str, str], BreakingPoint] = field(default_factory=dict)
    feasibility: dict[str, dict[str, float]] = field(default_factory=dict)
    tracking: dict[str, float] = field(default_factory=dict)
    literal: dict[tuple[str, str], SimResult] = field(default_factory=dict)
    inputs: dict[tuple[str, str], InputTrace] = field(default_factory=dict)
    noise: dict[str, dict[str, Any]] = field(default_factory=dict)
    noise_runs: dict[str, SimResult] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    seconds: float = 0.0
    quick: bool = False
    gains: dict[str, Gains] = field(default_factory=dict)
    fair: list[FairRow] = field(default_factory=list)
    provenance: dict[str, Any] = field(default_factory=dict)

    def by_radius(self, setting: str, controller: str) -> dict[float, BreakingPoint]:
        """Tube-exit breaking points of ``controller`` by collapse radius [m], smallest first."""
        out = {COLLAPSE_RADIUS: self.breaking[(setting, controller)]}
        out.update({r: b for (s, c, r), b in self.breaking_alt.items()
                    if s == setting and c == controller})
        return dict(sorted(out.items()))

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


