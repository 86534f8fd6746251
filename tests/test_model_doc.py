"""docs/model.md: part of the built site, numbered like the code cites it, and its numbers
agree with the code that computes them."""

import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

import quadbench as qb
from quadbench.experiments.breaking import feasibility_bound, tracking_bound
from quadbench.sim import IDEAL_TILT, prepare

ROOT = Path(__file__).resolve().parent.parent
MODEL = ROOT / "docs" / "model.md"
SECTIONS = ["§1 The paper model", "§2 The full rigid-body model", "§3 Vehicle presets",
            "§4 Control architecture, allocation and the tilt cone", "§5 Controllers",
            "§6 Reference trajectories", "§7 Disturbances and uncertainty",
            "§8 Scenarios, metrics, failure", "§9 Corrections to the paper",
            "§10 Public interface"]


def test_model_page_is_built_with_numbered_sections(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q",
                           "-f", str(ROOT / "mkdocs.yml"), "-d", str(tmp_path / "site")],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    page = (tmp_path / "site" / "model" / "index.html").read_text()
    positions = [page.find(s) for s in SECTIONS]
    assert all(p >= 0 for p in positions), dict(zip(SECTIONS, positions, strict=True))
    assert positions == sorted(positions)
    for sub in ("§8.1 Metrics", "§8.2 Collapse", "§8.3 Breaking point", "§8.4 Feasibility bound",
                "recovery_time", "peak_after_onset", "rotor reaction"):
        assert sub in page, sub


def test_feasibility_numbers_in_the_page_match_the_code():
    text = MODEL.read_text()
    p = qb.QuadParams.paper()
    for label, tilt, limit in (("ideal (α = 80°)", IDEAL_TILT, False),
                               ("physical (α = 40°)", p.max_tilt, True)):
        (row,) = [line for line in text.splitlines() if line.startswith(f"| {label} |")]
        cells = [c.strip().strip("*") for c in row.strip("|").split("|")][1:]
        b = feasibility_bound(p, tilt, thrust_limit=limit)
        assert float(cells[0]) == pytest.approx(b["s_thrust_up"], abs=5e-4)
        assert float(cells[1]) == pytest.approx(b["s_tilt"], abs=5e-5)
        assert (cells[2] == "none") == (not limit)
        if limit:
            assert float(cells[2]) == pytest.approx(b["s_thrust_max"], abs=5e-4)
        assert float(cells[3]) == pytest.approx(b["s_max"], abs=5e-5)
    m = re.search(r"s\* = ([0-9.]+) \(ideal\) and ([0-9.]+) \(physical\)", text)
    assert m is not None
    for value, kw, tilt in ((m.group(1), {"plant": "paper", "actuators": "ideal"}, IDEAL_TILT),
                            (m.group(2), {"plant": "full", "actuators": "physical"},
                             p.max_tilt)):
        s = prepare("pd", "paper-ramp", **kw)
        pp = qb.QuadParams.from_array(s.p_plant)
        t = s.grid(10)
        tb = tracking_bound(pp, tilt, s.reference(t), s.disturbance(t)[:, 0:3], kt=pp.kt,
                            thrust_limit=kw["actuators"] == "physical")
        assert float(value) == pytest.approx(tb, abs=5e-5)
    # the paper-faithful altitude offset the page quotes (0.12 m) is the simulated one
    assert "(k1 + k2) żd/(1 + k1k2)" in text
    res = qb.simulate("bsc-paper", "paper-nominal", log_every=0)
    assert res.metrics["sse_z"] == pytest.approx((3 + 3) * 0.2 / (1 + 9), rel=1e-6)
    assert math.isclose(res.metrics["sse_z"], 0.12, rel_tol=1e-3)


def test_no_reference_to_the_internal_spec_remains():
    """Users never see the team's working derivation: nothing in the repository names it
    (outside a changelog or history)."""
    needle = "SPEC" + ".md"
    proc = subprocess.run(["git", "-C", str(ROOT), "ls-files"], capture_output=True, text=True)
    if proc.returncode == 0:
        files = [ROOT / f for f in proc.stdout.splitlines()]
    else:  # not a checkout (an sdist): every text file of the tree
        files = [f for f in ROOT.rglob("*") if f.is_file() and ".venv" not in f.parts]
    hits = []
    for f in files:
        if "changelog" in f.name.lower() or "history" in f.name.lower() or not f.is_file():
            continue
        try:
            if needle in f.read_text(encoding="utf-8"):
                hits.append(str(f.relative_to(ROOT)))
        except UnicodeDecodeError:
            continue
    assert not hits
    out = subprocess.run([sys.executable, "-m", "quadbench", "--help"], capture_output=True,
                         text=True, check=True).stdout
    assert needle not in out and "docs/model.md" in out
    listing = subprocess.run([sys.executable, "-m", "quadbench", "list"], capture_output=True,
                             text=True, check=True).stdout
    assert "SPEC" not in listing
