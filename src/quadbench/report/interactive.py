"""Interactive figures in a self-contained page: Plotly specs, compact data, the page script.

Figures are plain Plotly JSON specs (dicts, no plotly.py objects: building those validates
every attribute and is slow). Their numeric arrays go into one shared store as base64
float32 and are referenced as ``{"$ref": key}``, so a time axis or a reference used by
twenty traces is written once. The page script decodes the store, renders every figure
in order, reports ``data-figures-rendered="n/N"`` on ``<body>`` (for checks in a headless
browser) and exposes ``window.quadbench.toggleController(name, on)``, which shows or hides
one controller in every figure at once.

The Plotly library itself (plotly.js, from the plotly Python package) is embedded in the
page: the report works offline and makes no network request.
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
from typing import Any

import numpy as np

__all__ = ["DataStore", "FigureSet", "page_script", "plotly_js"]

_CONFIG = {"displaylogo": False, "responsive": True, "showLink": False,
           "displayModeBar": "hover",
           "modeBarButtonsToRemove": ["select2d", "lasso2d", "sendDataToCloud"],
           "toImageButtonOptions": {"format": "svg"}}


def plotly_js() -> str:
    """Return the plotly.js bundle shipped with the plotly package (minified, about 4.8 MB)."""
    from plotly.offline import get_plotlyjs

    js: str = get_plotlyjs()
    return js


class DataStore:
    """Numeric arrays shared by the figures of one page, written once each."""

    def __init__(self) -> None:
        self._data: dict[str, str] = {}

    def ref(self, values: Any) -> dict[str, str]:
        """Store ``values`` (float32) and return the reference a trace puts in its place."""
        a = np.ascontiguousarray(np.asarray(values, dtype=np.float32))
        raw = a.tobytes()
        key = hashlib.blake2b(raw, digest_size=9).hexdigest()
        if key not in self._data:
            self._data[key] = base64.b64encode(raw).decode()
        return {"$ref": key}

    def to_json(self) -> str:
        """Return the store as JSON: ``{key: base64 float32}``."""
        return json.dumps(self._data, separators=(",", ":"))

    @property
    def nbytes(self) -> int:
        """Size of the encoded store [bytes]."""
        return sum(len(v) for v in self._data.values())


class FigureSet:
    """The interactive figures of a page and their shared data."""

    def __init__(self) -> None:
        self.store = DataStore()
        self.specs: dict[str, dict[str, Any]] = {}

    def add(self, fig_id: str, spec: dict[str, Any], caption: str, *,
            height: int | None = None, cls: str = "") -> str:
        """Register a figure; return its HTML (a placeholder the page script fills)."""
        if fig_id in self.specs:
            raise ValueError(f"duplicate figure id {fig_id!r}")
        spec = {**spec, "config": {**_CONFIG, **spec.get("config", {})}}
        self.specs[fig_id] = spec
        h = height or int(spec.get("layout", {}).get("height", 420))
        e = html.escape
        return (f'<figure class="ifig {e(cls)}" id="fig-{e(fig_id)}">'
                f'<div class="plot" data-fig="{e(fig_id)}" style="min-height:{h}px"></div>'
                f"<figcaption>{caption}</figcaption></figure>")

    def specs_json(self) -> str:
        """Return every figure's spec as one JSON object; ``</`` escaped for a script element."""
        return json.dumps(self.specs, separators=(",", ":"), allow_nan=False).replace(
            "</", "<\\/")

    def script(self) -> str:
        """Return the ``<script>`` elements: plotly.js, the data, the specs and the page script."""
        return (f"<script>{plotly_js()}</script>\n"
                f'<script id="qb-data" type="application/json">{self.store.to_json()}'
                f"</script>\n"
                f'<script id="qb-specs" type="application/json">{self.specs_json()}</script>\n'
                f"<script>{page_script()}</script>")


def page_script() -> str:
    """Return the page's own JavaScript: decode the store, render, count, toggle controllers."""
    return r"""
(function () {
  "use strict";
  var store = JSON.parse(document.getElementById("qb-data").textContent);
  var specs = JSON.parse(document.getElementById("qb-specs").textContent);
  var cache = {};
  function decode(key) {
    if (!(key in cache)) {
      var bin = atob(store[key]), bytes = new Uint8Array(bin.length);
      for (var i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
      cache[key] = new Float32Array(bytes.buffer);
    }
    return cache[key];
  }
  function resolve(v) {
    if (Array.isArray(v)) return v.map(resolve);
    if (v && typeof v === "object") {
      if (typeof v["$ref"] === "string") return decode(v["$ref"]);
      var out = {};
      for (var k in v) out[k] = resolve(v[k]);
      return out;
    }
    return v;
  }
  var hidden = {};  // controller -> true while toggled off
  var divs = Array.prototype.slice.call(document.querySelectorAll("div.plot[data-fig]"));
  var total = divs.length, rendered = 0;
  function report() {
    document.body.setAttribute("data-figures-rendered", rendered + "/" + total);
  }
  function controllerOf(trace) {
    return trace.meta && trace.meta.controller;
  }
  function applyHidden(gd) {
    var idx = [], vis = [];
    gd.data.forEach(function (t, i) {
      var c = controllerOf(t);
      if (c && c in hidden) { idx.push(i); vis.push(hidden[c] ? "legendonly" : true); }
    });
    if (idx.length) return Plotly.restyle(gd, {visible: vis}, idx);
    return Promise.resolve();
  }
  function renderOne(i) {
    if (i >= divs.length) {
      document.body.setAttribute("data-figures-done", "true");
      return;
    }
    var div = divs[i], spec = specs[div.getAttribute("data-fig")];
    var data = resolve(spec.data);
    Plotly.newPlot(div, data, resolve(spec.layout), spec.config).then(function (gd) {
      return applyHidden(gd).then(function () {
        if (gd.querySelector(".main-svg")) {
          rendered += 1;
          div.setAttribute("data-rendered", "1");
        }
        report();
      });
    }).catch(function (err) {
      console.error("figure " + div.getAttribute("data-fig") + ": " + err);
    }).then(function () { setTimeout(function () { renderOne(i + 1); }, 0); });
  }
  function toggleController(name, on) {
    hidden[name] = !on;
    document.querySelectorAll('input.qb-toggle[value="' + name + '"]').forEach(
      function (box) { box.checked = !!on; });
    document.querySelectorAll('[data-controller="' + name + '"]').forEach(
      function (el) { el.classList.toggle("qb-off", !on); });
    var jobs = divs.filter(function (d) { return d.getAttribute("data-rendered"); })
      .map(function (d) { return applyHidden(d); });
    return Promise.all(jobs).then(function () { return visibleTraces(name); });
  }
  function visibleTraces(name) {
    var n = 0;
    divs.forEach(function (d) {
      (d.data || []).forEach(function (t) {
        if (controllerOf(t) === name && (t.visible === undefined || t.visible === true)) n += 1;
      });
    });
    return n;
  }
  document.addEventListener("change", function (ev) {
    var box = ev.target;
    if (box.classList && box.classList.contains("qb-toggle")) {
      toggleController(box.value, box.checked);
    }
  });
  window.quadbench = {toggleController: toggleController, visibleTraces: visibleTraces,
                      figureCount: function () { return total; },
                      renderedCount: function () { return rendered; }};
  report();
  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", function () { renderOne(0); });
  } else { renderOne(0); }
})();
"""
