"""An adversarial user's plugins and arguments: one-line errors, safe names, clean stdout.

Each test is the reproducer of one item of the report: integer ranges (1), plugin text
printed literally (2), safe names (3), the ``prepare=`` hook's contract (4), ``--json``
stdout (5), ``sys.exit`` in a plugin (6), the ``--save`` file checked before the run (7) and
Python policies (8).
"""

import json
import os
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import quadbench as qb
from quadbench._checks import integer
from quadbench.control.gains import Gains, gain
from quadbench.control.pd import PDGains, pd_compute
from quadbench.control.plugins import load_plugin_file
from quadbench.control.registry import CONTROLLERS, PluginError, unregister
from test_plugins import _cli, _problems


def _one_error(out):
    """Assert a one-line user error (exit 2, no traceback); return the line."""
    assert out.returncode == 2, (out.returncode, out.stderr)
    assert "Traceback" not in out.stderr, out.stderr
    lines = _problems(out.stderr)
    assert len(lines) == 1 and lines[0].startswith("quadbench: error: "), out.stderr
    return lines[0]


_HEADER = """
    from dataclasses import dataclass
    from numba import njit
    import quadbench as qb
    from quadbench.control.gains import Gains, gain

    @dataclass(frozen=True)
    class G(Gains):
        k: float = gain(1.0, "1/s")

    @njit
    def law(t, x, r, g, pm, mem, dtc, u, aux, work):
        u[0] = pm[0] * 9.81
"""


def _plugin(tmp_path, name, body, header=_HEADER):
    f = tmp_path / name
    f.write_text(textwrap.dedent(header) + textwrap.dedent(body))
    return f


@pytest.fixture
def registered_here():
    """Names registered by a test, unregistered after it."""
    names: list[str] = []
    yield names
    unregister(n for n in names if n in CONTROLLERS)


# 1. integer arguments are range-checked (int64 at most, and a sensible bound) -------------

def test_integer_arguments_are_int64_at_most_with_one_line():
    with pytest.raises(qb.InvalidParameterError, match=r"n must be an integer >= 0 and <= "
                       r"9223372036854775807, got 9223372036854775808"):
        integer("n", 2**63, low=0)
    with pytest.raises(qb.InvalidParameterError, match="<= 9223372036854775807"):
        integer("n", np.uint64(2**64 - 1))
    with pytest.raises(qb.InvalidParameterError, match="log_every"):
        qb.simulate("pd", "hover", duration=0.5, log_every=2**63)
    # within int64 but beyond any run: the bound of a run's steps
    with pytest.raises(qb.InvalidParameterError, match=r"log_every must be an integer >= 0 "
                       r"and <= 50000000"):
        qb.sim.prepare("pd", "hover", duration=0.5, log_every=2**62)
    out = _cli("run", "-c", "pd", "-s", "hover", "--duration", 0.5, "--save", "x.csv",
               "--log-every", 2**63)
    line = _one_error(out)
    assert "--log-every" in line and "9223372036854775807" in line


# 2. plugin text is validated at registration and printed literally ------------------------

def test_plugin_text_is_one_printable_line_checked_at_registration(registered_here):
    bad_summaries = [3, "two\nlines", "\x1b[31mred\x1b[0m", "x" * 201]
    for summary in bad_summaries:
        with pytest.raises(PluginError, match="summary") as info:
            qb.register_controller("p-summary", pd_compute, PDGains, summary=summary,
                                   check=False)
        assert "\x1b" not in str(info.value) and "\n" not in str(info.value)

    @dataclass(frozen=True)
    class BadUnit(Gains):
        k: float = gain(1.0, "m/s\n[x]")

    @dataclass(frozen=True)
    class BadName(Gains):
        kπ: float = gain(1.0, "1/s")  # noqa: PLC2401 - the point of the test

    with pytest.raises(PluginError, match="unit of gain 'k'"):
        qb.register_controller("p-unit", pd_compute, BadUnit, check=False)
    with pytest.raises(PluginError, match="gain name 'kπ'"):
        qb.register_controller("p-gain-name", pd_compute, BadName, check=False)
    with pytest.raises(PluginError, match="origin"):
        qb.register_controller("p-origin", pd_compute, PDGains, origin="a\x1b[2Jb",
                               check=False)
    assert not {"p-summary", "p-unit", "p-gain-name", "p-origin"} & set(CONTROLLERS)
    # brackets and non-ASCII units are ordinary text
    registered_here.append("p-brackets")
    spec = qb.register_controller("p-brackets", pd_compute, PDGains, summary="[/] in [m/s²]",
                                  check=False)
    assert spec.summary == "[/] in [m/s²]"


def test_list_prints_plugin_summaries_literally(tmp_path):
    f = _plugin(tmp_path, "brackets.py", """
    qb.register_controller("p-brackets", law, G, summary="[/] speeds in [m/s], [bold]x[/bold]")
    """)
    out = _cli("list", "--plugin", f, env={"COLUMNS": "400"})
    assert out.returncode == 0, out.stderr
    assert "[/] speeds in [m/s], [bold]x[/bold]" in out.stdout


# 3. names are restricted to a safe alphabet, and shown escaped ----------------------------

@pytest.mark.parametrize("name", ["my.pd", "a#b", "Upper", "x" * 65, "", "-x", "1st",
                                  "\x1b[31mred", "a b", "p:q", 3, None])
def test_controller_names_are_a_safe_alphabet(name):
    with pytest.raises(PluginError, match="must be a short word: 1 to 64 lowercase") as info:
        qb.register_controller(name, pd_compute, PDGains, check=False)
    assert "\x1b" not in str(info.value)
    assert name not in CONTROLLERS


def test_scenario_names_and_descriptions_are_checked_at_construction():
    traj = qb.scenario("hover").trajectory
    for name in ("a.b", "[gains]", "Hover", "\x1b[2J"):
        with pytest.raises(qb.InvalidParameterError, match="Scenario.name") as info:
            qb.Scenario(name, 1, "", traj, 1.0)
        assert "\x1b" not in str(info.value)
    with pytest.raises(qb.InvalidParameterError, match="Scenario.description"):
        qb.Scenario("ok", 1, "two\nlines", traj, 1.0)
    with pytest.raises(qb.InvalidParameterError, match="Scenario.version"):
        qb.Scenario("ok", -1, "", traj, 1.0)
    assert qb.Scenario("my_hover-2", 1, "[m/s] text", traj, 1.0).name == "my_hover-2"
    assert all(qb.scenario(n).name == n for n in qb.scenarios())  # the built-ins pass


def test_a_name_with_an_escape_sequence_is_shown_escaped_on_the_cli(tmp_path):
    f = _plugin(tmp_path, "ansi.py", """
    qb.register_controller("\\x1b[31mred", law, G)
    """)
    out = _cli("list", "--plugin", f)
    line = _one_error(out)
    assert "\x1b" not in out.stderr and "\\x1b[31mred" in line and str(f) in line


# 4. the prepare= hook: its exceptions and its result -------------------------------------

@pytest.mark.parametrize(("hook", "message"), [
    (lambda g, m: None, "got NoneType None"),
    (lambda g, m: "abc", "got str 'abc'"),
    (lambda g, m: {"k": 1.0}, "got dict"),
    (lambda g, m: np.zeros(2), "got 2 numbers"),
    (lambda g, m: np.zeros((3, 3)), r"shape \(3, 3\)"),
    (lambda g, m: np.zeros(9, dtype=complex), "dtype complex128"),
    (lambda g, m: [1.0] * 8 + [float("nan")], "got nan at index 8"),
    (lambda g, m: np.zeros(5000), "got 5000 numbers"),
    (lambda g, m: 1 / 0, "raised ZeroDivisionError: division by zero"),
    (lambda g, m: sys.exit(7), r"called sys.exit\(7\)"),
])
def test_prepare_hook_errors_are_one_plugin_error(registered_here, hook, message):
    name = f"p-hook-{len(registered_here)}-{abs(hash(message)) % 10**6}"
    registered_here.append(name)
    qb.register_controller(name, pd_compute, PDGains, prepare=hook, check=False)
    with pytest.raises(PluginError) as info:
        qb.sim.prepare(name, "hover", duration=0.5)
    text = str(info.value)
    assert f"controller {name!r}: prepare=" in text and "\n" not in text
    assert __import__("re").search(message, text), text
    if "return" in text:
        assert "a 1-D array of 9 to 4096 finite real numbers" in text  # PDGains: 9 gains


def test_prepare_hook_result_is_a_fresh_float_array(registered_here):
    kept = [1.0] * 9 + [2]
    registered_here.append("p-hook-ok")
    qb.register_controller("p-hook-ok", pd_compute, PDGains, prepare=lambda g, m: kept,
                           check=False)
    s = qb.sim.prepare("p-hook-ok", "hover", duration=0.5)
    assert s.gains.dtype == np.float64 and s.gains.tolist() == [1.0] * 9 + [2.0]
    with pytest.raises(PluginError, match="prepare= must take"):
        qb.register_controller("p-hook-args", pd_compute, PDGains, prepare=lambda g: g,
                               check=False)
    with pytest.raises(PluginError, match="prepare= must be a function"):
        qb.register_controller("p-hook-3", pd_compute, PDGains, prepare=3, check=False)


def test_a_raising_prepare_hook_is_one_line_naming_file_and_controller(tmp_path):
    f = _plugin(tmp_path, "hook.py", """
    def prep(gains, model):
        raise RuntimeError("no Riccati solution\\n  with details")
    qb.register_controller("p-hook-cli", law, G, prepare=prep)
    """)
    line = _one_error(_cli("run", "--plugin", f, "-c", "p-hook-cli", "-s", "hover",
                           "--duration", 0.5))
    assert str(f) in line and "'p-hook-cli'" in line
    assert "raised RuntimeError: no Riccati solution" in line


# 5. --json: stdout carries the JSON only --------------------------------------------------

def test_run_json_stdout_is_only_json_whatever_the_plugin_prints(tmp_path):
    f = _plugin(tmp_path, "printer.py", """
    print("PY-IMPORT")

    @njit
    def noisy(t, x, r, g, pm, mem, dtc, u, aux, work):
        if t == 0.0:
            print("NUMBA-LAW")
        u[0] = pm[0] * 9.81

    def prep(gains, model):
        print("PY-PREPARE")
        return gains.to_array()

    qb.register_controller("p-printer", noisy, G, prepare=prep)
    """)
    out = _cli("run", "--plugin", f, "-c", "p-printer", "-s", "hover", "--duration", 0.5,
               "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["controller"] == "p-printer"  # nothing else on stdout
    for text in ("PY-IMPORT", "PY-PREPARE", "NUMBA-LAW"):  # kept, on stderr
        assert text in out.stderr, out.stderr


def test_bench_json_stdout_is_only_json(monkeypatch, capfd):
    import quadbench.sim.bench as bench
    from quadbench.cli.main import main

    class Fake:
        def as_dict(self):
            return {"single_ns": 1.0}

    def fake_benchmark(batch_runs):
        print("PY-PRINT")
        sys.stdout.flush()
        os.write(1, b"FD1-WRITE\n")  # what compiled code's printf does
        return Fake()

    monkeypatch.setattr(bench, "run_benchmark", fake_benchmark)
    assert main(["bench", "--json", "--runs", "1"]) == 0
    out, err = capfd.readouterr()
    assert json.loads(out) == {"single_ns": 1.0}
    assert "PY-PRINT" in err and "FD1-WRITE" in err


# 6. sys.exit in a plugin is a PluginError; Ctrl-C still interrupts ------------------------

@pytest.mark.parametrize(("body", "shown"), [
    ("import sys\nsys.exit(7)\n", "called sys.exit(7) while being imported"),
    ("raise SystemExit\n", "called sys.exit() while being imported"),
    ("import sys\nsys.exit('bye\\x1b[2J')\n",
     "called sys.exit('bye\\x1b[2J') while being imported"),
])
def test_sys_exit_at_plugin_import_is_a_plugin_error(tmp_path, body, shown):
    f = tmp_path / "exits.py"
    f.write_text(body)
    line = _one_error(_cli("list", "--plugin", f))
    assert line == f"quadbench: error: plugin {f}: {shown}"
    before = set(CONTROLLERS)
    with pytest.raises(PluginError, match="while being imported"):
        load_plugin_file(f)
    assert set(CONTROLLERS) == before


def test_keyboard_interrupt_at_plugin_import_still_interrupts(tmp_path):
    f = tmp_path / "interrupts.py"
    f.write_text("raise KeyboardInterrupt\n")
    out = _cli("list", "--plugin", f)
    assert out.returncode == 130, out.stderr
    with pytest.raises(KeyboardInterrupt):
        load_plugin_file(f)


# 7. the --save file is checked before the run ---------------------------------------------

def test_save_and_out_files_are_checked_before_the_run(tmp_path):
    marker = tmp_path / "prepared"
    f = _plugin(tmp_path, "marker.py", f"""
    def prep(gains, model):  # runs when the run is prepared: the work has started
        open({str(marker)!r}, "w").close()
        return gains.to_array()
    qb.register_controller("p-marker", law, G, prepare=prep)
    """)
    base = ("run", "--plugin", f, "-c", "p-marker", "-s", "hover", "--duration", 0.5)
    line = _one_error(_cli(*base, "--save", tmp_path / "UP.CSV"))
    assert "the suffix must be one of .csv, .parquet, .mat, .npz (lowercase)" in line
    assert not marker.exists()
    line = _one_error(_cli(*base, "--save", tmp_path / "run.txt"))
    assert not marker.exists()
    if Path("/proc").is_dir():
        line = _one_error(_cli(*base, "--save", "/proc/x.csv"))
        assert "'/proc/x.csv'" in line and not marker.exists()
    line = _one_error(_cli("animate", "hover", "--plugin", f, "-c", "p-marker", "--out",
                           tmp_path / "UP.GIF", "--duration", 0.5))
    assert ".gif" in line and not marker.exists()
    assert not list(tmp_path.glob(".quadbench-probe-*"))


# 8. Python policies: checked results, and a log the policy cannot change ------------------

@pytest.mark.parametrize(("result", "shown"), [
    ("abc", "got str 'abc'"),
    ({"u1": 1.0}, "got dict"),
    (1 + 2j, r"dtype complex128 and shape \(\)"),
    ([1.0, 2.0, 3.0], r"shape \(3,\)"),
    (np.zeros((2, 2)), r"shape \(2, 2\)"),
    ([float("nan")] * 4, "non-finite values"),
    (None, "got NoneType None"),
])
def test_a_policy_must_return_four_finite_numbers(result, shown):
    from quadbench.sim.stepper import simulate_policy

    with pytest.raises(qb.InvalidParameterError) as info:
        simulate_policy(lambda t, x, r: result, "hover", duration=0.5)
    text = str(info.value)
    assert text.startswith("the policy's result at t = 0 s must be 4 finite real numbers")
    assert __import__("re").search(shown, text), text


def test_policy_argument_and_name_are_checked():
    from quadbench.sim.stepper import simulate_policy

    with pytest.raises(qb.InvalidParameterError, match="policy must be a callable"):
        simulate_policy("pd", "hover", duration=0.5)
    with pytest.raises(qb.InvalidParameterError, match="name 'My Policy' must be a short word"):
        simulate_policy(lambda t, x, r: [0.0] * 4, "hover", duration=0.5, name="My Policy")


def test_a_policy_that_changes_its_state_argument_leaves_the_log_true():
    from quadbench.sim.stepper import simulate_policy

    hover = qb.QuadParams.paper().m * qb.QuadParams.paper().g

    def clean(t, x, r):
        return [hover, 0.0, 0.0, 0.0]

    def vandal(t, x, r):
        x[:] = 1e3  # the caller's array, not the plant's
        r[:] = 1e3
        return [hover, 0.0, 0.0, 0.0]

    a = simulate_policy(clean, "hover", duration=0.5)
    b = simulate_policy(vandal, "hover", duration=0.5)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.metrics == b.metrics
