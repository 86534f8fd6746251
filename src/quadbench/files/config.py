"""Experiment files in TOML, validated with pydantic: ``run --config``, sweeps and tuning.

A file is only parsed (``tomllib``), never executed or unpickled. Unknown keys, wrong types,
non-finite numbers and out-of-range values are rejected with one line that names the key,
the value and what is allowed (:class:`ConfigError`, a ``ValueError``).
"""

from __future__ import annotations

import math
from dataclasses import fields, replace
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..control.registry import controller_spec, controllers
from ..errors import InvalidParameterError, QuadbenchError, quote, shorten
from ..params import PRESETS, QuadParams
from ..scenarios import scenario as get_scenario

__all__ = ["GRID_KEYS", "ConfigError", "RunConfig", "SweepFile", "TuneFile", "load_config",
           "parse_config", "parse_scenarios"]

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Count = Annotated[int, Field(ge=1)]
Seed = Annotated[int, Field(ge=0, lt=2**64)]


def parse_scenarios(text: str) -> tuple[tuple[str, float], ...]:
    """Parse ``"name[:scale],..."`` (a disturbance scale per scenario, default 1)."""
    out = []
    for item in text.split(","):
        name, _, scale = item.strip().partition(":")
        get_scenario(name)
        try:
            s = float(scale) if scale else 1.0
        except ValueError:
            raise InvalidParameterError(f"scenario {item!r}: scale {scale!r} is not a number") \
                from None
        if not math.isfinite(s) or s < 0:
            raise InvalidParameterError(f"scenario {item!r}: scale must be finite and >= 0")
        out.append((name, s))
    return tuple(out)


class ConfigError(InvalidParameterError):
    """An experiment file is malformed; the message names the key."""


class _Model(BaseModel):
    # strict: "1.0" is not a number and true is not 1; ints are accepted as floats
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


def _known_controller(name: str) -> str:
    controller_spec(name)  # raises UnknownNameError (a ValueError) listing the valid names
    return name


def _known_scenario(name: str) -> str:
    get_scenario(name)
    return name


def _distinct(values: list[Any]) -> None:
    """Refuse a list that names a value twice (a sweep's axis, a tuning's controllers)."""
    seen: set[Any] = set()
    for v in values:
        if v in seen:
            raise ValueError(f"{quote(v)} is listed twice; list each once")
        seen.add(v)


class ParamsTable(_Model):
    """``[params]``: a preset and any field overrides (SI units)."""

    preset: Literal["paper", "crazyflie", "os4"] = "paper"
    m: Positive | None = None
    Ixx: Positive | None = None
    Iyy: Positive | None = None
    Izz: Positive | None = None
    l: Positive | None = None  # noqa: E741 (the arm length is called l in docs/model.md §1)
    kf: Positive | None = None
    km: Positive | None = None
    jr: NonNegative | None = None
    omega_min: NonNegative | None = None
    omega_max: Positive | None = None
    tau_m: NonNegative | None = None
    kt: NonNegative | None = None
    kr: NonNegative | None = None
    max_tilt: Positive | None = None
    g: NonNegative | None = None

    def build(self) -> QuadParams:
        """Return the preset with the overrides (QuadParams checks the combination)."""
        base = PRESETS[self.preset]()
        values = {k: v for k, v in self.model_dump().items() if k != "preset" and v is not None}
        return replace(base, **values)


def _control_steps(period: float, dt: float, dt_name: str) -> int:
    """Return the steps per control period; the period must be a whole multiple of ``dt``."""
    from ..sim import MAX_STEPS

    ratio = period / dt
    if not math.isfinite(ratio) or ratio > MAX_STEPS:
        raise ValueError(f"control_period {period!r} s is more than {MAX_STEPS:.0e} steps of "
                         f"{dt_name} = {dt!r} s")
    if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9 * max(ratio, 1.0):
        raise ValueError(f"control_period {period!r} s is not a whole multiple of "
                         f"{dt_name} = {dt!r} s")
    return int(round(ratio))


class RunConfig(_Model):
    """``quadbench run --config FILE``: one simulation.

    ``control_period`` [s] must be a whole multiple of ``dt`` [s]; ``gains`` overrides the
    controller's defaults by name.
    """

    controller: str
    scenario: str
    duration: Positive | None = None
    dt: Positive | None = None
    control_period: Positive | None = None
    disturbance_scale: NonNegative | None = None
    actuators: Literal["ideal", "physical"] | None = None
    plant: Literal["paper", "full"] | None = None
    seed: Seed | None = None
    x0: Annotated[list[Finite], Field(min_length=12, max_length=12)] | None = None
    collapse_radius: Positive | None = None
    gains: dict[str, Finite] | None = None
    params: ParamsTable | None = None

    @field_validator("controller")
    @classmethod
    def _controller(cls, v: str) -> str:
        return _known_controller(v)

    @field_validator("scenario")
    @classmethod
    def _scenario(cls, v: str) -> str:
        return _known_scenario(v)

    @model_validator(mode="after")
    def _check(self) -> RunConfig:
        dt = self.dt if self.dt is not None else get_scenario(self.scenario).dt
        if self.control_period is not None:
            _control_steps(self.control_period, dt, "dt")
        if self.gains is not None:
            spec = controller_spec(self.controller)
            names = [f.name for f in fields(spec.gains_type)]
            for k in self.gains:
                if k not in names:
                    raise ValueError(f"gains.{k}: not a gain of {self.controller}; valid: "
                                     f"{', '.join(names)}")
            try:
                spec.default_gains().with_values(**self.gains)
            except InvalidParameterError as exc:
                bad = next((k for k in self.gains if f".{k} " in str(exc)), "?")
                raise ValueError(f"gains.{bad}: {exc}") from None
        if self.params is not None:
            try:
                self.params.build()
            except InvalidParameterError as exc:
                raise ValueError(f"params: {exc}") from None
        return self

    def overrides(self, dt: float | None = None, source: str = "config") -> dict[str, Any]:
        """Keyword arguments of :func:`quadbench.simulate` for this file.

        ``dt`` overrides the file's step (``run --config FILE --dt X``); the file's
        ``control_period`` is kept, so it must also be a whole multiple of the new step.
        """
        out: dict[str, Any] = {}
        for key in ("duration", "dt", "disturbance_scale", "actuators", "plant", "seed",
                    "collapse_radius", "x0", "gains"):
            v = getattr(self, key)
            if v is not None:
                out[key] = v
        if dt is not None:
            out["dt"] = dt
        if self.control_period is not None:
            step = out.get("dt", get_scenario(self.scenario).dt)
            try:
                out["ctrl_every"] = _control_steps(self.control_period, step,
                                                   "--dt" if dt is not None else "dt")
            except ValueError as exc:
                raise ConfigError(f"{source}: {exc}") from None
        if self.params is not None:
            out["params"] = self.params.build()
        return out


GRID_KEYS = ("disturbance_scale", "mass_error", "inertia_error", "kf_error", "initial_offset",
         "wind_scale", "noise_scale")
Numbers = Annotated[list[Finite], Field(min_length=1)] | Finite


class GridTable(_Model):
    """``[grid]`` of a sweep: one value or a list per axis (``[low, high]`` in random mode)."""

    disturbance_scale: Numbers | None = None
    mass_error: Numbers | None = None
    inertia_error: Numbers | None = None
    kf_error: Numbers | None = None
    initial_offset: Numbers | None = None
    wind_scale: Numbers | None = None
    noise_scale: Numbers | None = None

    @model_validator(mode="after")
    def _ranges(self) -> GridTable:
        for k in GRID_KEYS:
            vals = self.values(k)
            if vals is None:
                continue
            if k in ("disturbance_scale", "wind_scale", "noise_scale") and min(vals) < 0:
                raise ValueError(f"grid.{k}: scales must be >= 0, got {list(vals)}")
            if k.endswith("_error") and min(vals) <= -1:
                raise ValueError(f"grid.{k}: relative errors must be > -1, got {list(vals)}")
            if k == "initial_offset" and min(vals) < 0:
                raise ValueError(f"grid.{k}: offsets must be >= 0 m, got {list(vals)}")
        return self

    def values(self, key: str) -> tuple[float, ...] | None:
        """Return the axis as a tuple of floats, or None when it is not swept."""
        v = getattr(self, key)
        if v is None:
            return None
        return tuple(float(x) for x in (v if isinstance(v, list) else [v]))


class SweepFile(_Model):
    """A sweep description (see :mod:`quadbench.experiments.sweep`)."""

    name: str = "sweep"
    controllers: Annotated[list[str], Field(min_length=1)]
    scenarios: Annotated[list[str], Field(min_length=1)]
    seeds: Count = 1
    duration: Positive | None = None
    dt: Positive | None = None
    plant: Literal["paper", "full"] = "paper"
    actuators: Literal["ideal", "physical"] = "ideal"
    chunk_size: Count = 500
    grid: GridTable = GridTable()
    mode: Literal["grid", "random"] = "grid"
    samples: Seed = 0
    sample_seed: Seed = 0

    @field_validator("controllers")
    @classmethod
    def _controllers(cls, v: list[str]) -> list[str]:
        _distinct(v)  # a repeated name would repeat every run's id columns
        return [_known_controller(x) for x in v]

    @field_validator("scenarios")
    @classmethod
    def _scenarios(cls, v: list[str]) -> list[str]:
        _distinct(v)
        return [_known_scenario(x) for x in v]

    @model_validator(mode="after")
    def _random(self) -> SweepFile:
        if self.mode == "grid":
            for k in GRID_KEYS:  # a repeated value would run the same cell twice
                vals = self.grid.values(k)
                if vals is not None:
                    try:
                        _distinct(list(vals))
                    except ValueError as exc:
                        raise ValueError(f"grid.{k}: {exc} (got {list(vals)})") from None
        if self.mode == "random":
            if self.samples < 1:
                raise ValueError("samples must be >= 1 with mode = 'random'")
            for k in GRID_KEYS:
                vals = self.grid.values(k)
                if vals is not None and (len(vals) != 2 or vals[0] > vals[1]):
                    raise ValueError(f"grid.{k}: random mode needs [low, high], got {list(vals)}")
        return self


class ObjectiveTable(_Model):
    """``[objective]`` weights of a tuning file (see ``TuneObjective``)."""

    w_ise: NonNegative = 1.0
    w_itae: NonNegative = 1.0
    w_yaw: NonNegative = 1.0
    w_effort: NonNegative = 0.01
    collapse_penalty: NonNegative = 100.0


class TuneFile(_Model):
    """``quadbench tune --config FILE``: what to tune and how."""

    controllers: Annotated[list[str], Field(min_length=1)] | Literal["all"]
    scenarios: Annotated[list[str], Field(min_length=1)] | None = None
    trials: Count = 40
    sampler: Literal["tpe", "cmaes"] = "tpe"
    seed: Seed = 0
    setting: Literal["ideal", "physical"] = "ideal"
    separation: Annotated[float, Field(ge=1, allow_inf_nan=False)] = 3.0
    duration: Positive | None = None
    jobs: Count = 1
    storage: str | None = None
    objective: ObjectiveTable = ObjectiveTable()

    @field_validator("controllers")
    @classmethod
    def _controllers(cls, v: list[str] | str) -> list[str] | str:
        if isinstance(v, str):
            return v
        _distinct(v)  # one study per controller
        return [_known_controller(x) for x in v]

    @field_validator("scenarios")
    @classmethod
    def _scenarios(cls, v: list[str] | None) -> list[str] | None:
        if v is not None:
            parse_scenarios(",".join(v))
        return v

    def names(self) -> list[str]:
        """Return the controllers to tune (``"all"``: every one with a search space)."""
        if self.controllers == "all":
            return [c for c in controllers() if controller_spec(c).default_gains().search_space()]
        return list(self.controllers)


M = TypeVar("M", bound=BaseModel)


def _valid_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str] | None:
    # walk the error location down nested models to list the keys allowed where it points
    cur: Any = model
    for part in loc[:-1]:
        fld = cur.model_fields.get(part) if isinstance(part, str) else None
        if fld is None:
            return None
        ann = fld.annotation
        subs = [a for a in getattr(ann, "__args__", (ann,))
                if isinstance(a, type) and issubclass(a, BaseModel)]
        if not subs:
            return None
        cur = subs[0]
    return list(cur.model_fields)


def _message(exc: ValidationError, model: type[BaseModel], source: str) -> str:
    err = exc.errors(include_url=False)[0]
    loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and "[" in p))
    key = ".".join(str(p) for p in loc) or "(file)"
    msg = str(err["msg"]).removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        valid = _valid_keys(model, loc)
        tail = f"; valid keys: {', '.join(valid)}" if valid else ""
        return f"{source}: unknown key {quote(key)}{tail}"
    if err["type"] == "missing":
        return f"{source}: missing key {key!r}"
    if msg.startswith(("grid.", "gains.", "params:")) or not loc:
        return f"{source}: {shorten(msg)}"
    value = err.get("input")
    # a validator's own message already shows the value
    shown = "" if isinstance(value, dict) or err["type"] == "value_error" else \
        f" (got {quote(value)})"
    return f"{source}: {key}: {msg}{shown}"


def parse_config(doc: dict[str, Any], model: type[M], source: str = "<config>") -> M:
    """Validate a parsed TOML document against ``model``; raise :class:`ConfigError`."""
    try:
        return model.model_validate(doc)
    except ValidationError as exc:
        raise ConfigError(_message(exc, model, source)) from None
    except QuadbenchError as exc:  # from a validator that used the package's own checks
        raise ConfigError(f"{source}: {exc}") from None


def load_config(path: str | Path, model: type[M]) -> M:
    """Read a TOML file and validate it against ``model``.

    The file must be a regular file of at most 1 MiB, nested at most 32 levels deep.
    """
    from ..store.userfiles import parse_toml, read_text

    try:
        doc = parse_toml(read_text(path, "config file"), f"config file {quote(str(path))}")
    except QuadbenchError as exc:
        raise ConfigError(str(exc)) from None
    return parse_config(doc, model, str(path))
