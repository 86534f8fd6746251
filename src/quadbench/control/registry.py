"""Registry of controllers: name → compiled law, gains dataclass and description.

Built-in controllers are registered here; plugins (a file given with ``--plugin`` or in
``QUADBENCH_PLUGINS``, an installed package's ``quadbench.controllers`` entry point, or a
call from Python) register with :func:`register_controller`. A registered plugin is a
controller like any other: :func:`controller_spec` finds it, and the engine compiles its
law on its own (:mod:`quadbench._core.kernels`).
"""

from __future__ import annotations

import inspect
import math
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import TEXT_LIMIT, name_problem, text
from ..errors import InvalidParameterError, UnknownNameError, first_line, printable, quote
from ..params import QuadParams
from .bsc import BSC_LANE_MEM, BSCGains, bsc_compute, bsc_lane, bsc_paper_compute
from .contract import LANE_SIGNATURE, LAW_ARGS, LAW_SIGNATURE, NMEM
from .dobsc import DOBSCGains, dobsc_compute
from .gains import Gains
from .ibs import IBSGains, ibs_compute
from .lqr import LQRGains, lqr_compute, lqr_prepare
from .openloop import OpenLoopInput, openloop_compute
from .pd import PD_LANE_MEM, PDGains, PDHoverGains, pd_compute, pd_hover_compute, pd_lane
from .pid import PIDGains, pid_compute
from .se3 import SE3_LANE_MEM, SE3Gains, se3_compute, se3_lane
from .smc import SMC_LANE_MEM, SMCGains, smc_compute, smc_lane

__all__ = ["BUILTIN", "CONTROLLERS", "ControllerSpec", "MAX_PREPARED", "PluginError",
           "UNIT_LIMIT", "controller_spec", "controllers", "register_controller", "registered",
           "unregister"]

BUILTIN = "built-in"
MAX_PREPARED = 4096
"""Most numbers a ``prepare=`` hook may return (LQR's 4×12 matrix is 48): each run of a batch
holds its own row of them."""
UNIT_LIMIT = 40
"""Most characters of a gain's unit."""
_GAIN_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,63}")  # a TOML bare key and an identifier


class PluginError(InvalidParameterError):
    """A plugin controller is malformed (the message names its file and the problem).

    The message quotes text from the plugin (its exceptions, a path): it is made printable
    (:func:`quadbench.errors.printable`), so it stays one line and cannot restyle a terminal.
    """

    def __init__(self, message: str) -> None:
        super().__init__(printable(str(message)))


def _plain(gains: Gains, model: QuadParams) -> np.ndarray:
    return gains.to_array()


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller.

    Attributes
    ----------
    name : str
        Registry name (CLI ``-c``).
    law : numba dispatcher
        The compiled law (see :mod:`quadbench.control.contract`).
    gains_type : type
        Its gains dataclass; ``gains_type()`` gives the defaults.
    summary : str
        One line: the law and its source.
    feedforward : bool
        Whether it feeds the reference's derivatives forward.
    prepare : callable
        ``(gains, model params) -> kernel gains array`` (e.g. LQR solves its Riccati
        equation here, once per run).
    public : bool
        Listed by :func:`controllers` (test-only inputs are not).
    origin : str
        ``"built-in"``, or where a plugin came from (its file, entry point or module).
    source : Path or None
        The file that defines the law (its bytes key the compiled kernel's cache).
    portable : bool
        Whether another process can load it (a file or an installed package), so its law
        may compile in a worker process.
    lane_law : numba dispatcher or None
        Its lane form, for batches (see :mod:`quadbench._core.lanepass`), or None.
    lane_mem : int
        Memory slots ``0 .. lane_mem − 1``: those the lane form may write.
    """

    name: str
    law: Any
    gains_type: type[Gains]
    summary: str
    feedforward: bool
    prepare: Callable[[Gains, QuadParams], np.ndarray] = _plain
    public: bool = True
    origin: str = BUILTIN
    source: Path | None = None
    portable: bool = True
    lane_law: Any = None
    lane_mem: int = 0

    def default_gains(self) -> Gains:
        """Return the default gains."""
        return self.gains_type()

    @property
    def builtin(self) -> bool:
        """True for the controllers that ship with quadbench."""
        return self.origin == BUILTIN

    @property
    def cacheable(self) -> bool:
        """Whether its compiled kernel may be cached on disk (its source is a file)."""
        return self.builtin or self.source is not None

    def source_key(self) -> bytes:
        """Bytes that identify the law's source (the kernel cache is keyed by them)."""
        if self.builtin:
            return f"built-in {self.name}".encode()  # its module is in the kernel key
        text = self.source.read_bytes() if self.source is not None else repr(
            id(self.law)).encode()
        return f"plugin {self.name} {self.origin}\n".encode() + text


CONTROLLERS: dict[str, ControllerSpec] = {}


def _register(spec: ControllerSpec) -> None:
    CONTROLLERS[spec.name] = spec


def _law_source(law: Any) -> Path | None:
    try:
        path = Path(inspect.getfile(law.py_func))
    except (TypeError, OSError, AttributeError):
        return None
    return path if path.is_file() else None


class _CheckedPrepare:
    """A plugin's ``prepare=`` hook, held to its contract (a class, so a spec still pickles).

    Whatever the hook raises (``sys.exit`` included, not Ctrl-C) becomes a one-line
    :class:`PluginError` naming the plugin and the controller, and its result must be what
    the law reads as ``g``: a 1-D array of finite real numbers, at least one per gain (the
    gains in field order, then anything the law computes from them), at most
    :data:`MAX_PREPARED`. It is returned as a fresh C-contiguous float64 array, so a hook
    that keeps and later changes its array cannot change a run's gains.
    """

    def __init__(self, hook: Callable[[Gains, QuadParams], Any], name: str, where: str,
                 n_gains: int) -> None:
        self.hook = hook
        self.name = name
        self.where = where
        self.n_gains = n_gains

    def _fail(self, msg: str) -> PluginError:
        return PluginError(f"plugin {self.where}: controller {self.name!r}: prepare= {msg}")

    def __call__(self, gains: Gains, model: QuadParams) -> np.ndarray:
        try:
            out = self.hook(gains, model)
        except SystemExit as exc:  # a plugin does not end the process; Ctrl-C still does
            raise self._fail(f"called sys.exit({_exit_code(exc)})") from None
        except Exception as exc:
            raise self._fail(f"raised {type(exc).__name__}: {first_line(exc)}") from None
        want = (f"a 1-D array of {self.n_gains} to {MAX_PREPARED} finite real numbers (the "
                "gains in field order, then what the law reads after them)")
        if isinstance(out, str | bytes | dict) or out is None:
            raise self._fail(f"must return {want}, got {type(out).__name__} {quote(out, 80)}")
        try:
            arr = np.asarray(out)
        except Exception:  # ragged nesting, an object whose __array__ fails
            raise self._fail(f"must return {want}, got {type(out).__name__} "
                             f"{quote(out, 80)}") from None
        if arr.dtype.kind not in "iuf" or arr.ndim != 1:
            raise self._fail(f"must return {want}, got {type(out).__name__} of dtype "
                             f"{arr.dtype} and shape {arr.shape}")
        if not self.n_gains <= arr.size <= MAX_PREPARED:
            raise self._fail(f"must return {want}, got {arr.size} numbers")
        res = np.array(arr, dtype=float, order="C")  # a copy, always
        bad = np.flatnonzero(~np.isfinite(res))
        if bad.size:
            raise self._fail(f"must return {want}, got {float(res[bad[0]])!r} at index {bad[0]}")
        return res


def _exit_code(exc: SystemExit) -> str:
    """Return the argument of the ``sys.exit`` call that raised ``exc``, as written."""
    return "" if exc.code is None else quote(exc.code, 80)


def _check_gains_fields(gains_type: type[Gains], fail: Callable[[str], PluginError]) -> None:
    # gain names are TOML keys of gains files and printed in tables; units are printed
    for f in fields(gains_type):
        if not _GAIN_NAME.fullmatch(f.name):
            raise fail(f"gain name {quote(f.name, 80)} of {gains_type.__name__} must be "
                       "1 to 64 ASCII letters, digits or '_', not starting with a digit")
        unit = f.metadata.get("unit", "")
        try:
            text(f"the unit of gain {f.name!r}", unit, UNIT_LIMIT)
        except InvalidParameterError as exc:
            raise fail(str(exc)) from None


def _check_lane_form(name: str, lane_law: Any, lane_mem: Any, n_args: int, check: bool,
                     fail: Callable[[str], PluginError]) -> None:
    import numba

    compiled = hasattr(lane_law, "py_func") and hasattr(lane_law, "compile")
    if not compiled and not (callable(lane_law)
                             and numba.config.DISABLE_JIT):  # type: ignore[attr-defined]
        raise fail(f"controller {name!r}: the lane form {quote(lane_law, 80)} is not compiled; "
                   "decorate it with @numba.njit")
    py = lane_law.py_func if compiled else lane_law
    if len(inspect.signature(py).parameters) != n_args:
        raise fail(f"controller {name!r}: the lane form must take the law's arguments "
                   f"({', '.join(LAW_ARGS)})")
    if isinstance(lane_mem, bool) or not isinstance(lane_mem, int) \
            or not 0 <= lane_mem <= NMEM:
        raise fail(f"controller {name!r}: lane_mem {quote(lane_mem, 80)} must be an integer in "
                   f"0..{NMEM}")
    if check and compiled:
        try:
            lane_law.compile(LANE_SIGNATURE)
        except Exception as exc:
            raise fail(f"controller {name!r}: the lane form does not compile: "
                       f"{first_line(exc)}") from None


def register_controller(name: str, law: Any, gains_type: type[Gains], *, summary: str = "",
                        feedforward: bool = False,
                        prepare: Callable[[Gains, QuadParams], np.ndarray] | None = None,
                        origin: str | None = None, portable: bool | None = None,
                        check: bool = True, lane_law: Any = None,
                        lane_mem: int = NMEM) -> ControllerSpec:
    """Register a controller written outside quadbench (a plugin).

    Parameters
    ----------
    name : str
        Registry name (``-c NAME``): 1 to 64 lowercase letters, digits, ``-`` or ``_``,
        starting with a letter (it is a TOML key and an item of comma-separated lists);
        must not clash with a built-in or another plugin.
    law : numba dispatcher
        A ``numba.njit`` function with the law contract's arguments
        ``(t, x, r, g, pm, mem, dtc, u, aux, work)`` (:mod:`quadbench.control.contract`).
    gains_type : type
        A frozen dataclass subclassing :class:`quadbench.control.gains.Gains` whose fields
        are declared with :func:`quadbench.control.gains.gain` (unit, bound, tuning range);
        field names are ASCII identifiers, units one line of at most 40 characters.
    summary : str
        One line for ``quadbench list`` (printable, at most 200 characters; printed as
        text, so ``[m/s]`` is fine).
    feedforward : bool
        Whether the law uses the reference's derivatives.
    prepare : callable, optional
        ``(gains, model params) -> gains array`` if the law needs more than the gains in
        field order (default: ``gains.to_array()``): a 1-D array of finite numbers, at
        least one per gain and at most :data:`MAX_PREPARED`. What it raises, or a result
        that is not such an array, is a :class:`PluginError` when a run is prepared.
    origin : str, optional
        Where it comes from (a file, an entry point); shown in errors. Default: the file
        that defines the law.
    portable : bool, optional
        Whether other processes can load it (set by the plugin loaders); default: False
        (laws registered from a running script compile in that process).
    check : bool
        Compile the law against the contract now, so a wrong law fails here in one line.
    lane_law : numba dispatcher, optional
        Its lane form, for batches (see :mod:`quadbench.control.contract`): the law's
        arguments, returning True where it did exactly what the law does.
    lane_mem : int
        The lane form writes memory slots ``0 .. lane_mem − 1`` only (default: all).

    Returns
    -------
    ControllerSpec
        The registered controller.

    Raises
    ------
    PluginError
        For a name outside the alphabet above or that clashes, a summary or unit that is
        not one line of printable text, a law that is not compiled with ``numba.njit``,
        wrong arguments, a law that does not compile, gains that are not a ``Gains``
        dataclass, or a ``prepare`` that is not a function of (gains, model params).
    """
    from .plugins import current_origin

    loading = current_origin()  # set while a plugin file or entry point is imported
    source = _law_source(law)
    where = origin or loading or (str(source) if source is not None else "<python>")
    if portable is None:
        portable = loading is not None

    def fail(msg: str) -> PluginError:
        return PluginError(f"plugin {where}: {msg}")

    problem = name_problem("controller name", name)
    if problem is not None:
        raise fail(problem)
    try:  # every text a listing, a report or an error prints (rich markup is escaped there)
        text(f"controller {name!r}: summary", summary)
        if origin is not None:
            text(f"controller {name!r}: origin", origin, 1000, empty=False)
    except InvalidParameterError as exc:
        raise fail(str(exc)) from None
    for flag, value in (("feedforward", feedforward), ("check", check)):
        if not isinstance(value, bool):
            raise fail(f"controller {name!r}: {flag} must be True or False, got {quote(value)}")
    if portable is not None and not isinstance(portable, bool):
        raise fail(f"controller {name!r}: portable must be True, False or None, "
                   f"got {quote(portable)}")
    if prepare is not None and not callable(prepare):
        raise fail(f"controller {name!r}: prepare= must be a function (gains, model params) "
                   f"-> gains array, got {quote(prepare, 80)}")
    if name in CONTROLLERS:
        what = "a built-in controller" if CONTROLLERS[name].builtin else "already registered"
        raise fail(f"controller name {name!r} is {what}; choose another name")
    if not (isinstance(gains_type, type) and issubclass(gains_type, Gains)):
        raise fail(f"controller {name!r}: gains must be a Gains dataclass (subclass of "
                   f"quadbench.control.gains.Gains), got {quote(gains_type, 80)}")
    try:
        defaults = gains_type()
    except Exception as exc:  # a dataclass without defaults, or defaults out of bounds
        raise fail(f"controller {name!r}: {gains_type.__name__}() must build the default "
                   f"gains: {first_line(exc)}") from None
    if not all(isinstance(getattr(defaults, f.name), float) and math.isfinite(
            getattr(defaults, f.name)) for f in fields(defaults)):
        raise fail(f"controller {name!r}: every field of {gains_type.__name__} must be a gain")
    _check_gains_fields(gains_type, lambda msg: fail(f"controller {name!r}: {msg}"))
    if prepare is not None:
        try:  # a hook that cannot take (gains, model params) fails here, not in a run
            inspect.signature(prepare).bind(defaults, QuadParams.paper())
        except TypeError:
            raise fail(f"controller {name!r}: prepare= must take (gains, model params), "
                       f"got {quote(prepare, 80)}") from None
        except ValueError:  # no signature to inspect (some builtins): checked when called
            pass
    if not hasattr(law, "py_func") or not hasattr(law, "compile"):
        if not callable(law):
            raise fail(f"controller {name!r}: the law {quote(law, 80)} is not a function")
        import numba

        if not numba.config.DISABLE_JIT:  # type: ignore[attr-defined]
            raise fail(f"controller {name!r}: the law {quote(getattr(law, '__name__', law), 80)}"
                       " is not compiled; decorate it with @numba.njit")
        py = law
    else:
        py = law.py_func
    params = list(inspect.signature(py).parameters.values())
    if len(params) != len(LAW_ARGS) or any(p.kind not in (p.POSITIONAL_ONLY,
                                                          p.POSITIONAL_OR_KEYWORD)
                                           for p in params):
        got = ", ".join(p.name for p in params)
        raise fail(f"controller {name!r}: the law takes ({got}) but must take "
                   f"({', '.join(LAW_ARGS)}) (see quadbench.control.contract)")
    if check and hasattr(law, "compile"):
        try:
            law.compile(LAW_SIGNATURE)
        except Exception as exc:
            raise fail(f"controller {name!r}: the law does not compile: "
                       f"{first_line(exc)}") from None
    if lane_law is not None:
        _check_lane_form(name, lane_law, lane_mem, len(params), check, fail)
    hook = (_plain if prepare is None
            else _CheckedPrepare(prepare, name, where, len(fields(gains_type))))
    spec = ControllerSpec(name=name, law=law, gains_type=gains_type, summary=summary or
                          f"plugin ({printable(where)[:TEXT_LIMIT - 10]})",
                          feedforward=feedforward, prepare=hook, origin=where, source=source,
                          portable=bool(portable), lane_law=lane_law,
                          lane_mem=lane_mem if lane_law is not None else 0)
    _register(spec)
    return spec


_register(ControllerSpec("open-loop", openloop_compute, OpenLoopInput,
                         "constant U, for model tests", False, public=False))
_register(ControllerSpec("pd", pd_compute, PDGains,
                         "PD cascade, no cancellation or feedforward (the paper's PDC)", False,
                         lane_law=pd_lane, lane_mem=PD_LANE_MEM))
_register(ControllerSpec("pd-hover", pd_hover_compute, PDHoverGains,
                         "near-hover linear PD, small-angle allocation (minimal baseline)", False))
_register(ControllerSpec("pid", pid_compute, PIDGains,
                         "PID cascade with clamping anti-windup and feedforward", True))
_register(ControllerSpec("bsc", bsc_compute, BSCGains,
                         "backstepping with feedforward and model cancellation "
                         "(docs/model.md §5)", True, lane_law=bsc_lane,
                         lane_mem=BSC_LANE_MEM))
_register(ControllerSpec("bsc-paper", bsc_paper_compute, BSCGains,
                         "the paper's backstepping, signs corrected, no feedforward (Saibi et al.)",
                         False))
_register(ControllerSpec("smc", smc_compute, SMCGains,
                         "sliding mode, sign/sat/tanh switching (the paper's SMC)", True,
                         lane_law=smc_lane, lane_mem=SMC_LANE_MEM))
_register(ControllerSpec("ibs", ibs_compute, IBSGains,
                         "integral backstepping (Bouabdallah & Siegwart 2007)", True))
_register(ControllerSpec("dobsc", dobsc_compute, DOBSCGains,
                         "backstepping + linear extended state observer per channel", True))
_register(ControllerSpec("se3", se3_compute, SE3Gains,
                         "geometric tracking on SE(3) (Lee, Leok & McClamroch 2010)", True,
                         lane_law=se3_lane, lane_mem=SE3_LANE_MEM))
_register(ControllerSpec("lqr", lqr_compute, LQRGains,
                         "hover-linearised LQR with flatness feedforward", True,
                         prepare=lqr_prepare))


def _discover() -> None:
    from .plugins import discover

    discover()


def controller_spec(name: str) -> ControllerSpec:
    """Return the spec of controller ``name`` (plugins from the environment included)."""
    spec = CONTROLLERS.get(name)
    if spec is None:
        _discover()
        spec = CONTROLLERS.get(name)
    if spec is None:
        raise UnknownNameError("controller", name, controllers())
    return spec


def registered(origin: str | None = None) -> list[str]:
    """Return every registered name (hidden ones too), in order; only ``origin``'s if given.

    Unlike :func:`controllers` this loads no plugin: it is what the plugin loader uses to
    see what a file registered.
    """
    return [n for n, s in CONTROLLERS.items() if origin is None or s.origin == origin]


def unregister(names: Iterable[str]) -> None:
    """Remove the plugin controllers ``names`` (a plugin file whose import failed).

    Built-in controllers cannot be removed (:class:`PluginError`).
    """
    names = list(names)
    for n in names:
        if n in CONTROLLERS and CONTROLLERS[n].builtin:
            raise PluginError(f"controller {n!r} is built in and cannot be unregistered")
    for n in names:
        CONTROLLERS.pop(n, None)


def controllers() -> list[str]:
    """Return the names of the public controllers, in registry order (plugins last)."""
    _discover()
    return [n for n, s in CONTROLLERS.items() if s.public]
