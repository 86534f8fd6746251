"""`quadbench paper --quick`: the files, the HTML tables, and a headless-Chromium render."""

import base64
import gzip
import json
import os
import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

_REPORTS: dict[bool, Path] = {}


def paper_report(tmp_path_factory, quick: bool = True) -> Path:
    """``quadbench paper [--quick]`` written once per test process (shared by the modules)."""
    if quick not in _REPORTS:
        out = tmp_path_factory.mktemp("paper-quick" if quick else "paper")
        proc = subprocess.run([sys.executable, "-m", "quadbench", "paper",
                               *(["--quick"] if quick else []), "--out", str(out)],
                              capture_output=True, text=True, timeout=900)
        assert proc.returncode == 0, proc.stderr
        out.with_suffix(".stderr").write_text(proc.stderr)  # beside the report, not in it
        _REPORTS[quick] = out
    return _REPORTS[quick]


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    return paper_report(tmp_path_factory, quick=True)


def test_paper_in_a_pipe_prints_one_line_per_phase(report):
    lines = report.with_suffix(".stderr").read_text().splitlines()
    phases = [ln.split("] ", 1)[1].split(":", 1)[0] for ln in lines
              if ln.startswith("quadbench paper: [")]
    # the phases of run_paper, then the report: a line at each change of phase
    for phase in ("ideal setting, paper scenarios", "ideal setting, breaking points",
                  "physical setting, paper scenarios", "report"):
        assert phase in phases
    # a phase's line says how far it is, not only the controller it names
    bp = next(ln for ln in lines if "ideal setting, breaking points:" in ln)
    assert re.search(r"breaking points: \S+ done \(\d+/\d+\)$", bp), bp
    assert lines[-1].startswith("quadbench paper: done in")


class _Tables(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tables, self.imgs, self.rows = set(), 0, {}
        self._current = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table":
            self._current = a.get("id")
            self.tables.add(self._current)
        if tag == "tr" and self._current:
            self.rows[self._current] = self.rows.get(self._current, 0) + 1
        if tag == "img":
            assert a["src"].startswith("data:image/png;base64,")
            self.imgs += 1


def test_report_files_and_tables(report):
    for name in ("report.html", "metrics.csv", "metrics.json"):
        assert (report / name).stat().st_size > 0
    # the paper trio and bsc, each without and with the ramp, two 3D views, four comparisons
    # and the literal ramp (issue 15: the HTML figures are interactive, test_report_browser)
    assert len(list((report / "figures").glob("*.png"))) >= 15
    p = _Tables()
    p.feed((report / "report.html").read_text())
    assert {"claims", "metrics", "breaking"} <= p.tables
    assert p.rows["claims"] >= 10 and p.rows["metrics"] >= 16
    assert p.imgs == 2  # the static 3D paths; every other figure is interactive
    text = (report / "report.html").read_text()
    assert "cannot be rejected by a 0.2 kg vehicle" in text
    assert "not meaningful" in text


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    if os.environ.get("CI"):
        pytest.fail("chromium is not installed (.ci/run installs Debian's chromium)")
    pytest.skip("chromium not installed here (apt-get install chromium); CI runs this test")


_DONE = "document.body.getAttribute('data-figures-done') === 'true'"


@pytest.fixture(scope="module")
def page(report):
    """The quick report opened in headless Chromium (DevTools pipe), every figure drawn."""
    from quadbench.report.browser import Browser

    with Browser(_chromium(), width=1280, height=900) as b:
        b.open(report / "report.html", wait_for=_DONE)
        yield b


def test_report_is_self_contained_offline(report, page):
    text = (report / "report.html").read_text()
    # nothing to fetch: no script, style sheet or image from anywhere but the file itself
    assert not re.findall(r"<(?:script|link|img|iframe)\b[^>]*\b(?:src|href)=\"(?!data:)",
                          text)
    assert re.findall(r"<img\b[^>]*\bsrc=\"data:image/png;base64,", text)
    # plotly.js itself is embedded, gzip-compressed: it unpacks to the library the page ran
    packed = re.search(r'<script id="qb-plotly" type="application/gzip;base64">([^<]+)<',
                       text).group(1)
    js = gzip.decompress(base64.b64decode(packed)).decode()
    assert js.startswith("/**\n* plotly.js") and len(js) > 1_000_000
    version = re.search(r"plotly\.js \([^)]*\) v(\d+\.\d+\.\d+)|plotly\.js v(\d+\.\d+\.\d+)",
                        js[:200])
    assert version and page.eval("Plotly.version") in version.groups()
    assert page.requests() == [(report / "report.html").resolve().as_uri()]
    assert page.console_errors() == []


def test_every_interactive_figure_is_rendered(report, page):
    n_specs = len(json.loads(page.eval("document.getElementById('qb-specs').textContent")))
    rendered, total = page.eval("document.body.getAttribute('data-figures-rendered')").split("/")
    assert int(total) == n_specs == page.eval("document.querySelectorAll('div.plot').length")
    assert rendered == total and int(total) >= 15  # 8 paper sheets, comparison, literal
    # each one drew its traces, not an empty frame
    empty = page.eval("""Array.from(document.querySelectorAll('div.plot')).filter(function (d) {
        return !d.querySelector('.main-svg') || d.querySelectorAll('g.trace').length === 0;
      }).map(function (d) { return d.getAttribute('data-fig'); })""")
    assert empty == []
    assert page.eval("document.body.getAttribute('data-images-loaded')") == "2/2"  # 3D paths


def test_toggling_a_controller_hides_it_everywhere(page):
    count = "window.quadbench.visibleTraces({!r})"
    smc, pd = page.eval(count.format("smc")), page.eval(count.format("pd"))
    assert smc >= 20 and pd >= 20
    # through the page, as a reader does: untick smc's box
    page.eval("document.querySelector('input.qb-toggle[value=\"smc\"]').click()")
    for _ in range(50):
        if page.eval(count.format("smc")) == 0:
            break
        page.pump(0.1)
    assert page.eval(count.format("smc")) == 0
    assert page.eval(count.format("pd")) == pd  # the others stay
    hidden = page.eval("""Array.from(document.querySelectorAll('div.plot')).every(function (d) {
        return d.data.filter(function (t) { return t.meta && t.meta.controller === 'smc'; })
                     .every(function (t) { return t.visible === 'legendonly'; }); })""")
    assert hidden
    assert page.eval("document.querySelectorAll('tr[data-controller=\"smc\"]:not(.qb-off)')"
                     ".length") == 0
    assert page.eval("window.quadbench.toggleController('smc', true)") == smc
    assert page.eval("document.querySelector('input.qb-toggle[value=\"smc\"]').checked")


_TEXT_BOXES = r"""
(function () {
  var bad = [];
  document.querySelectorAll("div.plot[data-fig]").forEach(function (d) {
    var els = Array.prototype.slice.call(d.querySelectorAll("svg text")).filter(function (e) {
      var r = e.getBoundingClientRect();
      return !e.closest(".hoverlayer") && r.width > 0 && r.height > 0 && e.textContent.trim();
    });
    var bs = els.map(function (e) { return e.getBoundingClientRect(); });
    var dr = d.getBoundingClientRect();
    for (var i = 0; i < els.length; i++) {
      if (bs[i].left < dr.left - 1 || bs[i].right > dr.right + 1)
        bad.push(d.getAttribute("data-fig") + ": " + els[i].textContent + " is cut");
      for (var j = i + 1; j < els.length; j++) {
        var w = Math.min(bs[i].right, bs[j].right) - Math.max(bs[i].left, bs[j].left);
        var h = Math.min(bs[i].bottom, bs[j].bottom) - Math.max(bs[i].top, bs[j].top);
        if (w > 0.5 && h > 0.5)
          bad.push(d.getAttribute("data-fig") + ": '" + els[i].textContent + "' over '" +
                   els[j].textContent + "'");
      }
    }
  });
  return bad;
})()
"""

_TABLE_WIDTHS = r"""
(function () {
  var out = [];
  document.querySelectorAll("table").forEach(function (t) {
    var box = t.parentElement;
    out.push({id: t.id, table: t.getBoundingClientRect().width,
              box: box.getBoundingClientRect().width,
              scrolls: getComputedStyle(box).overflowX === "auto"});
  });
  return {tables: out, body: document.body.getBoundingClientRect().width,
          page: document.documentElement.scrollWidth, view: window.innerWidth};
})()
"""


def test_layout_holds_tables_fit_and_no_label_overlaps(report, page):
    got = page.eval(_TABLE_WIDTHS)
    assert len(got["tables"]) >= 15
    wide = [t for t in got["tables"] if t["table"] > t["box"] + 0.5]
    assert wide == [], wide  # at 1280 px every table fits its container, no scrolling
    assert got["page"] <= got["view"]  # and the page itself never scrolls sideways
    assert page.eval(_TEXT_BOXES) == []  # no text of an interactive figure over another
    from quadbench.report.browser import Browser

    # on a narrow screen a table may scroll, but only inside its own box
    with Browser(_chromium(), width=760, height=900) as narrow:
        narrow.open(report / "report.html", wait_for=_DONE)
        got = narrow.eval(_TABLE_WIDTHS)
        for t in got["tables"]:
            assert t["table"] <= t["box"] + 0.5 or t["scrolls"], t
            assert t["box"] <= got["body"] + 0.5, t
        assert got["page"] <= got["view"]


def test_screenshots_command_writes_small_pictures(report, tmp_path):
    import matplotlib.image

    _chromium()
    proc = subprocess.run([sys.executable, "-m", "quadbench", "screenshots", str(report),
                           "--out", str(tmp_path)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    for name in ("report-paper", "report-comparison"):
        f = tmp_path / f"{name}.png"
        assert f.stat().st_size < 400_000  # small enough for the repository
        img = matplotlib.image.imread(f)[..., :3]
        assert img.shape[1] == 960 and img.shape[0] > 600
        assert np.mean(np.any(img < 0.9, axis=-1)) > 0.05 and img.std() > 0.05  # not blank


def test_readme_shows_the_two_screenshots():
    root = Path(__file__).resolve().parent.parent
    readme = (root / "README.md").read_text()
    for name in ("report-paper", "report-comparison"):
        assert f"](docs/img/{name}.png)" in readme
        f = root / "docs" / "img" / f"{name}.png"
        assert 10_000 < f.stat().st_size < 400_000
