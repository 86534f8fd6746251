"""CLI contract (docs/model.md §10): JSON output and one-line errors with exit status 2."""

import json
import subprocess
import sys

import pytest

from quadbench.cli.main import main


def test_run_json_has_contract_keys(capsys):
    assert main(["run", "-c", "pd", "-s", "paper-ramp", "--disturbance-scale", "0.05",
                 "--duration", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"controller", "scenario", "status", "collapse_time", "metrics"} <= set(out)
    keys = ("rmse_x rmse_y rmse_z rmse_psi rmse_pos max_err_pos sse_x sse_y sse_z sse_psi "
            "iae_x iae_y iae_z ise_x ise_y ise_z itae_x itae_y itae_z effort_u1 effort_u2 "
            "effort_u3 effort_u4 tv_u1 tv_u2 tv_u3 tv_u4 sat_fraction").split()
    assert set(keys) <= set(out["metrics"])


@pytest.mark.parametrize("argv", [
    ["run", "-c", "nope", "-s", "paper-nominal"],
    ["run", "-c", "pd", "-s", "nope"],
    ["run", "-c", "pd", "-s", "hover", "--dt", "0"],
    ["run", "-c", "pd", "-s", "hover", "--duration", "-1"],
    ["run", "-c", "pd", "-s", "hover", "--disturbance-scale", "abc"],
    ["run", "-c", "pd", "-s", "hover", "--bogus"],
    ["run", "-c", "pd", "-s", "hover", "--plant", "quantum"],
])
def test_bad_input_exits_2_with_one_line(argv):
    proc = subprocess.run([sys.executable, "-m", "quadbench", *argv], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    bad = argv[-1] if argv[-1] != "nope" else "nope"
    assert bad.lstrip("-") in lines[0] or "nope" in lines[0]
