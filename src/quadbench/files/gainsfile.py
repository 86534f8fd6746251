"""Gains files: controller gains in TOML, for ``run``, ``paper`` and ``sweep --gains FILE``.

``quadbench tune`` writes them; people may write them by hand. The layout::

    [gains.bsc]            # any subset of BSCGains' fields; the rest keep their defaults
    k1_att = 23.5
    k2_att = 31.0

    [tuning.bsc]           # optional: how these gains were found (written by tune)
    objective = 1.2e-4
    default_objective = 2.9e-4
    trials = 40

    [provenance.bsc]       # optional: what wrote them (quadbench.files.provenance, by tune)
    quadbench = "0.1.0"
    git_commit = "..."
    date = "2025-01-01T12:00:00+00:00"

The file is parsed, never executed; every key is checked against the controller's gains
dataclass, and a bad key or value raises :class:`InvalidParameterError` naming it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from ..control.gains import Gains
from ..control.registry import CONTROLLERS, controller_spec, controllers
from ..errors import InvalidParameterError, quote
from ..store.atomic import atomic_write_text

__all__ = ["GainsFile", "dumps_gains", "gains_for", "load_gains", "parse_gains", "save_gains"]

_TOP = ("gains", "tuning", "provenance")


@dataclass(frozen=True)
class GainsFile:
    """Gains per controller, and optional tuning provenance per controller.

    Attributes
    ----------
    gains : dict
        ``{controller name: Gains}`` (complete objects: unspecified fields are defaults).
    tuning : dict
        ``{controller name: {key: value}}``; scalars and lists of strings only.
    provenance : dict
        ``{controller name: {key: text}}``: what wrote those gains
        (:func:`quadbench.files.provenance.provenance`: version, commit, date, Python, NumPy,
        Numba, platform, command line).
    """

    gains: dict[str, Gains] = field(default_factory=dict)
    tuning: dict[str, dict[str, Any]] = field(default_factory=dict)
    provenance: dict[str, dict[str, str | None]] = field(default_factory=dict)

    def merged(self, other: GainsFile) -> GainsFile:
        """Return this file updated with ``other``'s controllers (other wins)."""
        return GainsFile({**self.gains, **other.gains}, {**self.tuning, **other.tuning},
                         {**self.provenance, **other.provenance})


def _fail(source: str, key: str, msg: str) -> InvalidParameterError:
    return InvalidParameterError(f"gains file {source!r}: {key}: {msg}")


def _table(source: str, key: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise _fail(source, key, f"must be a table, got {value!r}")
    return value


def _controller(source: str, key: str, name: str) -> None:
    if name not in CONTROLLERS or not CONTROLLERS[name].public:
        raise _fail(source, key, f"unknown controller {name!r}; valid: {', '.join(controllers())}")


def parse_gains(doc: dict[str, Any], source: str = "<gains>") -> GainsFile:
    """Validate a parsed TOML document (see the module docstring)."""
    for key in doc:
        if key not in _TOP:
            raise _fail(source, key, f"unknown key; valid top-level tables: {', '.join(_TOP)}")
    gains: dict[str, Gains] = {}
    for name, table in _table(source, "gains", doc.get("gains", {})).items():
        _controller(source, f"gains.{name}", name)
        spec = controller_spec(name)
        values = _table(source, f"gains.{name}", table)
        names = [f.name for f in fields(spec.gains_type)]
        for k, v in values.items():
            label = f"gains.{name}.{k}"
            if k not in names:
                raise _fail(source, label, f"not a gain of {name}; valid: {', '.join(names)}")
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise _fail(source, label, f"must be a number, got {v!r}")
        try:
            gains[name] = spec.default_gains().with_values(**values)
        except InvalidParameterError as exc:  # range checks of the gains dataclass
            bad = next((k for k in values if f".{k} " in str(exc)), "?")
            raise _fail(source, f"gains.{name}.{bad}", str(exc)) from None
    tuning: dict[str, dict[str, Any]] = {}
    for name, table in _table(source, "tuning", doc.get("tuning", {})).items():
        _controller(source, f"tuning.{name}", name)
        meta = _table(source, f"tuning.{name}", table)
        for k, v in meta.items():
            ok = isinstance(v, str | int | float | bool) or (
                isinstance(v, list) and all(isinstance(x, str) for x in v))
            if not ok:
                raise _fail(source, f"tuning.{name}.{k}",
                            f"must be a number, string or list of strings, got {v!r}")
        tuning[name] = dict(meta)
    prov: dict[str, dict[str, str | None]] = {}
    for name, table in _table(source, "provenance", doc.get("provenance", {})).items():
        _controller(source, f"provenance.{name}", name)
        meta = _table(source, f"provenance.{name}", table)
        for k, v in meta.items():
            if not isinstance(v, str):
                raise _fail(source, f"provenance.{name}.{k}", f"must be a string, got {v!r}")
        prov[name] = dict(meta)
    return GainsFile(gains, tuning, prov)


def load_gains(path: str | Path) -> GainsFile:
    """Read and validate a gains file (a regular file of at most 1 MiB)."""
    from ..store.userfiles import parse_toml, read_text

    p = str(path)
    doc = parse_toml(read_text(p, "gains file"), f"gains file {quote(p)}")
    return parse_gains(doc, p)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest repr round-trips exactly
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # a valid TOML basic string
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


def dumps_gains(gf: GainsFile) -> str:
    """Return the TOML text of a gains file (every gain written, in field order)."""
    out = ["# quadbench gains file: `quadbench run|paper|sweep --gains FILE` reads it", ""]
    for name in sorted(gf.gains):
        out.append(f"[gains.{name}]")
        for k, v in gf.gains[name].as_dict().items():
            out.append(f"{k} = {_toml_value(v)}")
        out.append("")
    for name in sorted(gf.tuning):
        out.append(f"[tuning.{name}]")
        for k, v in gf.tuning[name].items():
            out.append(f"{k} = {_toml_value(v)}")
        out.append("")
    for name in sorted(gf.provenance):
        out.append(f"[provenance.{name}]")
        for key, text in gf.provenance[name].items():
            if text is not None:  # TOML has no null: an unknown commit is left out
                out.append(f"{key} = {_toml_value(str(text))}")
        out.append("")
    return "\n".join(out)


def save_gains(path: str | Path, gf: GainsFile) -> None:
    """Write a gains file atomically (a reader never sees half a file)."""
    atomic_write_text(path, dumps_gains(gf))


def gains_for(gf: GainsFile | None, controller: str) -> Gains | None:
    """Return the file's gains for ``controller``, or None if it has none."""
    return None if gf is None else gf.gains.get(controller)
