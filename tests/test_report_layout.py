"""Issue 29: the default report is light, draws fast and holds its layout on any screen.

``quadbench paper`` (the default, ten controllers) is opened in headless Chromium at 390,
760 and 1280 px: no text of a figure (panel and axis titles, tick labels, the legend) is
cut off or drawn over another or over a panel, the tool bar stays out of the figure, no
number in a table breaks across lines or runs out of its cell, a table wider than the page
scrolls inside its own box and the page itself never scrolls sideways. The page is at most
5 MB and draws every figure within 3 s of the start of its load (scaled by a fixed piece of
browser work timed on the spot, when the machine is slower than when it was quiet).
"""

import base64
import gzip
import re
import statistics

import pytest

from test_report import _chromium, paper_report

_DONE = "document.body.getAttribute('data-figures-done') === 'true'"

FIGURES = r"""
(function () {
  function box(r) { return {l: r.left, r: r.right, t: r.top, b: r.bottom}; }
  function meet(a, b, tol) {
    return Math.min(a.r, b.r) - Math.max(a.l, b.l) > tol &&
           Math.min(a.b, b.b) - Math.max(a.t, b.t) > tol;
  }
  var bad = [], seen = [];
  document.querySelectorAll("div.plot[data-fig]").forEach(function (d) {
    var id = d.getAttribute("data-fig"), dr = box(d.getBoundingClientRect());
    var texts = Array.prototype.slice.call(d.querySelectorAll(".main-svg text"))
      .filter(function (e) {
        var r = e.getBoundingClientRect();
        return !e.closest(".hoverlayer") && r.width > 0 && r.height > 0 && e.textContent.trim();
      }).map(function (e) {
        var kind = e.closest(".legend") ? "legend" : e.classList.contains("gtitle") ? "title" :
          e.closest(".annotation") ? "annotation" : "tick";
        return {b: box(e.getBoundingClientRect()), text: e.textContent.trim().slice(0, 40),
                kind: kind};
      });
    var panels = Array.prototype.slice.call(d.querySelectorAll(".draglayer .nsewdrag"))
      .map(function (e) { return box(e.getBoundingClientRect()); });
    var legend = d.querySelector(".main-svg .legend .bg");
    var lb = legend ? box(legend.getBoundingClientRect()) : null;
    texts.forEach(function (t, i) {
      if (t.b.l < dr.l - 1 || t.b.r > dr.r + 1 || t.b.t < dr.t - 1 || t.b.b > dr.b + 1)
        bad.push(id + ": " + t.kind + " '" + t.text + "' is cut off");
      for (var j = i + 1; j < texts.length; j++) {
        if (meet(t.b, texts[j].b, 0.5))
          bad.push(id + ": " + t.kind + " '" + t.text + "' over " + texts[j].kind + " '" +
                   texts[j].text + "'");
      }
      if (lb && t.kind !== "legend" && meet(t.b, lb, 0.5))
        bad.push(id + ": the legend covers " + t.kind + " '" + t.text + "'");
      if (t.kind !== "tick") panels.forEach(function (p) {
        if (meet(t.b, p, 1.0)) bad.push(id + ": " + t.kind + " '" + t.text + "' over a panel");
      });
    });
    if (lb) panels.forEach(function (p) {
      if (meet(lb, p, 0.5)) bad.push(id + ": the legend is over a panel");
    });
    var bar = d.querySelector(".modebar"), svg = d.querySelector(".main-svg");
    if (!bar || !svg) bad.push(id + ": no tool bar or no figure");
    else if (bar.getBoundingClientRect().bottom > svg.getBoundingClientRect().top + 0.5)
      bad.push(id + ": the tool bar reaches into the figure");
    seen.push({id: id, layout: d.getAttribute("data-layout"), texts: texts.length,
               panels: panels.length, width: dr.r - dr.l});
  });
  return {bad: bad, figures: seen};
})()
"""

TABLES = r"""
(function () {
  var bad = [], tokens = 0, tables = 0;
  var num = /[−+-]?\d[\d.,]*(?:e[−+-]?\d+)?\*?/g;
  var body = document.body.getBoundingClientRect().width;
  document.querySelectorAll("table").forEach(function (t) {
    tables += 1;
    var name = t.id || "a table", box = t.parentElement;
    var tw = t.getBoundingClientRect().width, bw = box.getBoundingClientRect().width;
    var scrolls = ["auto", "scroll"].indexOf(getComputedStyle(box).overflowX) >= 0;
    if (tw > bw + 0.5 && !scrolls) bad.push(name + ": wider than its box, which does not scroll");
    if (bw > body + 0.5) bad.push(name + ": its box is wider than the page");
    t.querySelectorAll("td, th").forEach(function (cell) {
      var cb = cell.getBoundingClientRect(), all = document.createRange();
      all.selectNodeContents(cell);
      var ab = all.getBoundingClientRect();
      if (ab.width > 0 && (ab.left < cb.left - 1 || ab.right > cb.right + 1))
        bad.push(name + ": '" + cell.textContent.trim().slice(0, 30) + "' runs out of its cell");
      var walk = document.createTreeWalker(cell, NodeFilter.SHOW_TEXT), node;
      while ((node = walk.nextNode())) {
        var s = node.nodeValue, m;
        num.lastIndex = 0;
        while ((m = num.exec(s))) {
          if (m[0].length < 3) continue;
          tokens += 1;
          var r = document.createRange();
          r.setStart(node, m.index);
          r.setEnd(node, m.index + m[0].length);
          var lines = {};
          Array.prototype.forEach.call(r.getClientRects(), function (q) {
            if (q.width > 0) lines[Math.round(q.top)] = 1;
          });
          if (Object.keys(lines).length > 1)
            bad.push(name + ": the number '" + m[0] + "' is broken across lines");
        }
      }
    });
  });
  return {bad: bad, tokens: tokens, tables: tables,
          page: document.documentElement.scrollWidth, view: window.innerWidth};
})()
"""


@pytest.fixture(scope="module")
def full_report(tmp_path_factory):
    """The default ``quadbench paper`` (every controller), written once."""
    return paper_report(tmp_path_factory, quick=False)


def test_page_weight_is_at_most_5_mb(full_report):
    text = (full_report / "report.html").read_text()
    size = len(text.encode())
    assert size <= 5_000_000, size
    parts = {name: len(m.group(1)) for name, m in (
        ("plotly", re.search(r'<script id="qb-plotly"[^>]*>([^<]*)<', text)),
        ("data", re.search(r'<script id="qb-data"[^>]*>([^<]*)<', text)),
        ("specs", re.search(r'<script id="qb-specs"[^>]*>(.*?)</script>', text, re.S)))}
    images = sum(len(m) for m in re.findall(r'src="data:image/png;base64,([^"]*)"', text))
    assert parts["plotly"] < 800_000 and images < 300_000, (parts, images)
    # the images are small PNGs about as wide as the page shows them
    for b64 in re.findall(r'src="data:image/png;base64,([^"]*)"', text):
        png = base64.b64decode(b64)
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and 600 <= int.from_bytes(png[16:20], "big") <= 1000
    # the library unpacks to plotly.js: nothing else hides in the compressed part
    js = gzip.decompress(base64.b64decode(re.search(
        r'<script id="qb-plotly"[^>]*>([^<]*)<', text).group(1))).decode()
    assert js.startswith("/**\n* plotly.js") and "window.Plotly" in js


@pytest.mark.parametrize(("width", "layout"), [(390, "narrow"), (760, "medium"),
                                               (1280, "wide")])
def test_nothing_overlaps_or_is_cut_at_every_width(full_report, width, layout):
    from quadbench.report.browser import Browser

    with Browser(_chromium(), width=width, height=900) as b:
        b.open(full_report / "report.html", wait_for=_DONE)
        rendered, total = b.eval("document.body.getAttribute('data-figures-rendered')") \
            .split("/")
        assert rendered == total and int(total) >= 16
        figs = b.eval(FIGURES)
        tables = b.eval(TABLES)
        assert b.console_errors() == []
    assert figs["bad"] == [], "\n".join(figs["bad"][:30])
    # every figure drew texts and panels, in the layout made for the width of its box
    assert all(f["texts"] > 10 and f["panels"] >= 1 for f in figs["figures"])
    for f in figs["figures"]:
        made_for = "narrow" if f["width"] < 560 else "medium" if f["width"] < 1000 else "wide"
        assert f["layout"] == made_for, f
    assert sum(f["layout"] == layout for f in figs["figures"]) >= len(figs["figures"]) - 1
    assert tables["tables"] >= 15 and tables["tokens"] > 500
    assert tables["bad"] == [], "\n".join(tables["bad"][:30])
    assert tables["page"] <= tables["view"]  # the page never scrolls sideways


def test_a_narrower_window_redraws_the_figures_for_it(full_report):
    from quadbench.report.browser import Browser

    with Browser(_chromium(), width=1280, height=900) as b:
        b.open(full_report / "report.html", wait_for=_DONE)
        fig = "document.querySelector('div[data-fig=\"cmp-error-ideal\"]')"
        assert b.eval(f"{fig}.getAttribute('data-layout')") == "wide"
        wide_cols = b.eval(f"new Set(Array.from({fig}.querySelectorAll('.nsewdrag'))"
                           ".map(function (e) { return e.getBoundingClientRect().left; })).size")
        b.call("Emulation.setDeviceMetricsOverride", {"width": 390, "height": 900,
                                                      "deviceScaleFactor": 1, "mobile": False})
        for _ in range(50):
            if b.eval(f"{fig}.getAttribute('data-layout')") == "narrow":
                break
            b.pump(0.1)
        assert b.eval(f"{fig}.getAttribute('data-layout')") == "narrow"
        b.pump(0.3)
        narrow_cols = b.eval(f"new Set(Array.from({fig}.querySelectorAll('.nsewdrag'))"
                             ".map(function (e) { return e.getBoundingClientRect().left; }))"
                             ".size")
        assert wide_cols == 5 and narrow_cols == 2  # small multiples in fewer columns
        assert b.eval(FIGURES)["bad"] == []


# a fixed piece of the work a page does (SVG text measured, JSON parsed), in a blank page
_WORK = r"""(function () {
  var t0 = performance.now(), ns = "http://www.w3.org/2000/svg";
  var svg = document.createElementNS(ns, "svg"), w = 0;
  document.body.appendChild(svg);
  for (var i = 0; i < 1500; i++) {
    var t = document.createElementNS(ns, "text");
    t.textContent = "label " + i;
    t.setAttribute("x", i % 300);
    t.setAttribute("y", (i / 300 | 0) * 10);
    svg.appendChild(t);
    w += t.getBoundingClientRect().width;
  }
  svg.remove();
  var o = [];
  for (var j = 0; j < 20000; j++) o.push({a: j, b: "x" + j, c: [j, 2 * j]});
  JSON.parse(JSON.stringify(o));
  return performance.now() - t0;
})()"""
WORK_QUIET_MS = 300.0
"""``_WORK`` on this 2-core machine when nothing else runs (median of five, 2026-12-22)."""


def test_every_figure_is_drawn_within_3_s(full_report, tmp_path):
    from quadbench.report.browser import Browser

    blank = tmp_path / "blank.html"
    blank.write_text("<!DOCTYPE html><html><head><title>blank</title></head><body></body>"
                     "</html>")

    def work(b):
        out = []
        for _ in range(3):
            b.open(blank)
            out.append(b.eval(_WORK))
        return statistics.median(out)

    tries = []
    # a time against the clock on a shared machine: the best of three fresh browsers, each
    # load judged against the fixed work timed just before and just after it
    for _ in range(3):
        with Browser(_chromium(), width=1280, height=900) as b:
            b.open(blank)
            empty = b.eval("performance.getEntriesByType('navigation')[0].loadEventEnd")
            before = work(b)
            b.open(full_report / "report.html", wait_for=_DONE)
            timing = b.eval("window.quadbench.timing")
            rendered = b.eval("document.body.getAttribute('data-figures-rendered')")
            after = work(b)
        assert rendered.split("/")[0] == rendered.split("/")[1]
        slower = max(1.0, (before + after) / 2 / WORK_QUIET_MS)
        done = timing["done"]  # ms from the start of the navigation to the last figure
        tries.append((done, 3000.0 * slower, empty, before, after, timing))
        print(f"every figure drawn {done} ms after the load began (limit {3000 * slower:.0f} "
              f"ms: the fixed work took {before:.0f} and {after:.0f} ms, {slower:.2f}x "
              f"quiet; a blank page loads in {empty:.0f} ms); {timing}")
        if done <= 3000.0 * slower:
            break
    assert any(done <= limit for done, limit, *_ in tries), tries
