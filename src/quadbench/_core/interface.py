"""The engine's interface, declared once: every argument of a compiled entry, in one table.

:data:`ENTRY` lists the arguments of an engine entry (the generated module that runs lane
groups ``g0 .. g1 − 1`` of :func:`quadbench._core.engine.run_impl`): name, Numba type,
meaning, unit and the tuple ``run_impl`` receives it in. Everything else is derived from it:

- :data:`ENTRY_SIGNATURE`, the Numba signature every engine entry is compiled with;
- :class:`EngineArgs`, the typed carrier (a NamedTuple) in which callers build the
  arguments by name (:func:`quadbench.sim.engine_call`, :func:`quadbench.sim.run_batch`);
- :func:`entry_params` and :func:`impl_call`, the parameter list and the ``run_impl``
  call that :mod:`quadbench._core.kernels` writes into the generated modules, and that the
  plain-Python twin (:func:`impl_args`) uses.

:data:`ENV_STEP` and :data:`ENV_OBSERVE` do the same for the Gymnasium kernels
(:mod:`quadbench.envs.kernel`), :data:`STEP` for the plant stepper of Python-side
controllers. Adding an argument is one row here (and its use in the loop body).
"""

from __future__ import annotations

from collections import namedtuple
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from numba import types

__all__ = ["ENTRY", "ENTRY_SIGNATURE", "ENV_OBSERVE", "ENV_STEP", "PAPER", "PLANT_FULL",
           "PLANT_PAPER", "STEP", "Arg", "EngineArgs", "EnvObserveArgs", "EnvStepArgs",
           "entry_params", "impl_args", "impl_call", "params", "plant_marker", "position"]

PLANT_PAPER = 0
PLANT_FULL = 1

PAPER = None
"""The paper plant as compiled code receives it (``plant``); the full plant is ``PLANT_FULL``.

Compiled code branches on ``plant is PAPER``, and Numba prunes such a branch at compile
time (it prunes a branch on ``is None``, not one on a constant int): an engine then
compiles its own plant's code only, about 2 s less per engine (measured 2026-12-20).
"""


def plant_marker(plant: int) -> int | None:
    """Return the ``plant`` argument of compiled code for ``PLANT_PAPER`` or ``PLANT_FULL``."""
    return PAPER if plant == PLANT_PAPER else PLANT_FULL


_I = types.int64
_B = types.boolean
_F = types.float64
_A1 = types.float64[::1]
_A2 = types.float64[:, ::1]
_I1 = types.int64[::1]


@dataclass(frozen=True)
class Arg:
    """One argument of a compiled entry.

    ``group`` names the tuple the loop body receives it in (arrays of one kind travel
    together); ``entry_only`` arguments are used by the entry itself (the group range)
    and not passed on.
    """

    name: str
    nbtype: Any
    meaning: str
    unit: str = ""
    group: str | None = None
    entry_only: bool = False


ENTRY: tuple[Arg, ...] = (
    Arg("law", _I, "address of the controller's compiled law (quadbench._core.lawcall)"),
    Arg("lanes_law", _I, "address of its lane pass for LANES lanes, 0: none "
        "(the single-run entries pass None on)"),
    Arg("n_runs", _I, "runs in the per-run arrays"),
    Arg("lanes", _I, "lanes per group; must equal the entry's", entry_only=True),
    Arg("g0", _I, "first lane group to run", entry_only=True),
    Arg("g1", _I, "one past the last lane group to run", entry_only=True),
    Arg("physical", _B, "physical actuators (rotor-speed clipping) instead of ideal ones"),
    Arg("p_plant", _A1, "plant parameters (NP,), shared", "SI"),
    Arg("eff", _A1, "rotor effectiveness (4,), 1 = healthy, shared"),
    Arg("gains", _A2, "gains array per run (n_runs, ≥ the law's gains)", "SI",
        group="per_run"),
    Arg("p_ctrl", _A2, "the controller's model per run (n_runs, NP)", "SI", group="per_run"),
    Arg("x0", _A2, "initial paper-order state per run (n_runs, NX)", "rad, rad/s, m, m/s",
        group="per_run"),
    Arg("dist_scale", _A2, "disturbance column multipliers per run (n_runs, NDIST)",
        group="per_run"),
    Arg("noise_std", _A2, "measurement-noise standard deviations per run (n_runs, NX)",
        "rad, rad/s, m, m/s", group="per_run"),
    Arg("seeds", _I1, "noise generator key per run (n_runs,) (quadbench._jit.rng.rng_init)",
        group="per_run"),
    Arg("traj", _A1, "reference program (quadbench.trajectories.ref_eval)",
        group="reference"),
    Arg("tdata", _A1, "the reference program's data", group="reference"),
    Arg("ref_table", _A2, "reference rows at the control instants (a table program only)",
        "m, m/s, …, rad", group="reference"),
    Arg("dprog", _A2, "disturbance program rows (quadbench.disturbances.dist_eval)",
        group="disturbance"),
    Arg("dtable", _A2, "table of the other disturbances at the half steps", "N, N·m, m/s",
        group="disturbance"),
    Arg("dt", _F, "integration step", "s"),
    Arg("n_steps", _I, "integration steps per run"),
    Arg("ctrl_every", _I, "integration steps per control period"),
    Arg("opts", _A1, "run options (NOPT,): collapse radius, grace, onset, … "
        "(quadbench.metrics.O_*); the entry's own copy (an interrupt writes it: "
        "quadbench._core.engine.halt)", "m, s, rad"),
    Arg("acc", _A2, "output: metric accumulators (n_runs, NMET)", group="outputs"),
    Arg("status", _I1, "output: engine status per run (ST_*)", group="outputs"),
    Arg("stop", _I1, "output: the step at which each run ended", group="outputs"),
    Arg("log_every", _I, "log every log_every-th control step of the first run (0: none)"),
    Arg("log_t", _A1, "log: time (rows,)", "s", group="logs"),
    Arg("log_x", _A2, "log: paper-order state (rows, NX)", "rad, rad/s, m, m/s",
        group="logs"),
    Arg("log_s", _A2, "log: full-plant state (rows, NS); 0 rows for the paper plant",
        group="logs"),
    Arg("log_u", _A2, "log: commanded U (rows, NU)", "N, N·m", group="logs"),
    Arg("log_aux", _A2, "log: the law's auxiliary outputs (rows, NAUX)", group="logs"),
)
"""The arguments of an engine entry, in order."""

def _carrier(name: str, table: Sequence[Arg]) -> Any:
    # a NamedTuple with the table's names as fields (Any to type checkers, which cannot
    # see fields computed from a table)
    return namedtuple(name, [a.name for a in table])


ENTRY_SIGNATURE = types.void(*(a.nbtype for a in ENTRY))
"""Signature of every generated engine entry."""

EngineArgs = _carrier("EngineArgs", ENTRY)
EngineArgs.__doc__ = """The arguments of an engine entry by name (fields: :data:`ENTRY`).

``run(*args)`` calls an entry; the output arrays are then read back by name
(``args.acc``, ``args.log_t``)."""


def params(table: Sequence[Arg]) -> str:
    """Return the comma-separated parameter names of ``table``."""
    return ", ".join(a.name for a in table)


def entry_params() -> str:
    """Return the parameter list of an engine entry (the generated ``run``)."""
    return params(ENTRY)


def _grouped(table: Sequence[Arg], value: Any) -> list[Any]:
    # the arguments passed on, each group as a tuple at the place of its first member
    out: list[Any] = []
    groups: dict[str, list[Any]] = {}
    for a in table:
        if a.entry_only:
            continue
        v = value(a)
        if a.group is None:
            out.append(v)
        elif a.group in groups:
            groups[a.group].append(v)
        else:
            groups[a.group] = [v]
            out.append(groups[a.group])
    return [tuple(v) if isinstance(v, list) else v for v in out]


def impl_call(lanes_law: str = "lanes_law") -> str:
    """Return the arguments of the ``run_impl`` call in a generated entry, as source text.

    ``lanes_law``: the text passed for the lane pass (``"None"`` in the single-run
    entries, so Numba leaves the batch-only code out of their compile).
    """
    parts = _grouped(ENTRY, lambda a: lanes_law if a.name == "lanes_law" else a.name)
    return ", ".join(f"({', '.join(p)})" if isinstance(p, tuple) else p for p in parts)


def impl_args(args: Any, lanes_law: Any) -> list[Any]:
    """Return the ``run_impl`` arguments (after plant, lanes and group) from ``args``.

    The plain-Python twin of the generated entries; ``args`` is an :class:`EngineArgs`.
    """
    return _grouped(ENTRY, lambda a: lanes_law if a.name == "lanes_law"
                    else getattr(args, a.name))


STEP: tuple[Arg, ...] = (
    Arg("physical", _B, "physical actuators"),
    Arg("p_plant", _A1, "plant parameters (NP,)", "SI"),
    Arg("eff", _A1, "rotor effectiveness (4,)"),
    Arg("s", _A2, "plant states (N, NS), advanced in place"),
    Arg("trig", _A2, "paper plant: the RK4's sines and cosines (N, 6), advanced in place"),
    Arg("u_cmd", _A2, "commanded U per plant (N, 4)", "N, N·m"),
    Arg("dprog", _A2, "disturbance program"),
    Arg("dtable", _A2, "disturbance table"),
    Arg("row0", _I, "half-step row of the first step"),
    Arg("dist_scale", _A2, "disturbance column multipliers (N, NDIST)"),
    Arg("dt", _F, "integration step", "s"),
    Arg("n_sub", _I, "steps to take"),
    Arg("rotor_reaction", _B, "full plant: yaw reaction of accelerating rotors"),
    Arg("first", _B, "first call of the runs"),
    Arg("flags", _I1, "output: actuator flags (N,)"),
)
"""Arguments of the plant stepper for Python-side controllers (after plant and lanes)."""

ENV_STEP: tuple[Arg, ...] = (
    Arg("physical", _B, "physical actuators"),
    Arg("mode", _I, "MODE_U or MODE_ATTITUDE"),
    Arg("p_plant", _A1, "plant parameters (NP,)", "SI"),
    Arg("eff", _A1, "rotor effectiveness (4,)"),
    Arg("s", _A2, "world states (N, NS); the step advances them in place"),
    Arg("trig", _A2, "paper plant: the RK4's sines and cosines (N, 6)"),
    Arg("actions", _A2, "actions in [−1, 1] (N, 4)"),
    Arg("k", _I1, "physics step of each world (N,)"),
    Arg("first", types.boolean[::1], "first step of an episode (N,)"),
    Arg("dist_scale", _A2, "disturbance column multipliers (N, NDIST)"),
    Arg("dprog", _A2, "disturbance program"),
    Arg("dtable", _A2, "disturbance table"),
    Arg("traj", _A1, "reference program"),
    Arg("tdata", _A1, "reference data"),
    Arg("ref_table", _A2, "reference table (one row per environment step)"),
    Arg("dt", _F, "physics step", "s"),
    Arg("n_sub", _I, "physics steps per environment step"),
    Arg("n_steps", _I, "physics steps per episode"),
    Arg("rotor_reaction", _B, "full plant: yaw reaction of accelerating rotors"),
    Arg("noise_std", _A1, "measurement-noise standard deviations (NX,)",
        "rad, rad/s, m, m/s"),
    Arg("rng", types.int64[:, ::1], "per-world noise generators (N, 4)"),
    Arg("spare", _A2, "per-world cached normal variate (N, 1)"),
    Arg("opts", _A1, "run options (NOPT,)"),
    Arg("w0", _I, "first world to step"),
    Arg("w1", _I, "one past the last world to step"),
    Arg("live", types.boolean[::1], "worlds to step (N,)"),
    Arg("obs", types.float32[:, ::1], "output: observations (N, 18)"),
    Arg("reward", types.float64[::1], "output: rewards (N,)"),
    Arg("terminated", types.boolean[::1], "output: collapse (N,)"),
    Arg("truncated", types.boolean[::1], "output: end of episode without collapse (N,)"),
    Arg("err", types.float64[::1], "output: position error (N,)", "m"),
    Arg("flags", _I1, "output: actuator flags (N,)"),
)
"""Arguments of the Gymnasium step kernel (after the plant)."""

_ENV_ARG = {a.name: a for a in ENV_STEP}
ENV_OBSERVE: tuple[Arg, ...] = tuple(_ENV_ARG[n] for n in (
    "s", "k", "dt", "traj", "tdata", "ref_table", "n_sub", "noise_std", "rng", "spare", "obs"))
"""Arguments of the Gymnasium observation kernel (after the plant)."""

EnvStepArgs = _carrier("EnvStepArgs", ENV_STEP)
EnvStepArgs.__doc__ = "The Gymnasium step kernel's arguments by name (fields: :data:`ENV_STEP`)."

EnvObserveArgs = _carrier("EnvObserveArgs", ENV_OBSERVE)
EnvObserveArgs.__doc__ = ("The Gymnasium observation kernel's arguments by name (fields: "
                          ":data:`ENV_OBSERVE`).")


def position(table: Sequence[Arg], name: str) -> int:
    """Return the position of argument ``name`` in ``table`` (for a call built once)."""
    return [a.name for a in table].index(name)
