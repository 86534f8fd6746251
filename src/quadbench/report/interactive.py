"""Interactive figures in a self-contained page: Plotly specs, compact data, the page script.

Figures are plain Plotly JSON specs (dicts, no plotly.py objects: building those validates
every attribute and is slow). Their numeric arrays go into one shared store and are
referenced as ``{"$ref": key}``, so a time axis or a reference used by twenty traces is
written once; a trace decimated for the screen (:func:`minmax_indices`) refers to its time
axis and the indices it keeps (``{"$take": [axis, indices]}``), two bytes a point before
compression instead of four. The store is one binary buffer (float32 values, uint16
index steps), gzip-compressed and base64-encoded.

The Plotly library itself (one of :data:`PLOTLY_BUNDLES`: plotly.js's "basic" distribution
for the paper report, 1.2 MB) is embedded gzip-compressed too (0.53 MB encoded): the page
script decompresses both with the browser's ``DecompressionStream`` and runs plotly.js from
the text it gets, so the report works offline and makes no request.

The page script then draws every figure in order, each with the layout made for its
width (a spec's ``variants``: ``"medium"`` and ``"narrow"`` layouts for boxes under
:data:`WIDTH_CLASSES` px, e.g. fewer columns of small multiples, wrapped titles; drawn
again when a box changes class), reports ``data-figures-rendered="n/N"`` on ``<body>``
(for checks in a headless browser), records how long each step took in
``window.quadbench.timing`` [ms since navigation start] and exposes
``window.quadbench.toggleController(name, on)``, which shows or hides one controller in
every figure at once.
"""

from __future__ import annotations

import base64
import gzip
import hashlib
import html
import json
from functools import cache
from typing import Any

import numpy as np

__all__ = ["PLOTLY_BUNDLES", "WIDTH_CLASSES", "DataStore", "FigureSet", "bundle_for",
           "minmax_indices", "page_script", "plotly_js_gz"]

WIDTH_CLASSES = (("narrow", 560), ("medium", 1000))
"""A figure's box narrower than the number [CSS px] is drawn with that variant of its
layout (when the spec has one); boxes at least 1000 px wide get the spec's own layout."""

_CONFIG = {"displaylogo": False, "responsive": True, "showLink": False,
           # only while the pointer is over the figure, and in a strip above it (report.css
           # moves it there): never over a panel, a title or the legend
           "displayModeBar": "hover",
           "modeBarButtonsToRemove": ["select2d", "lasso2d", "sendDataToCloud",
                                      "autoScale2d", "toggleSpikelines",
                                      "hoverClosestCartesian", "hoverCompareCartesian"],
           "toImageButtonOptions": {"format": "svg"}}


PLOTLY_BUNDLES = (("plotly-basic.min.js.gz", frozenset({"scatter", "bar", "pie"})),
                  ("plotly-cartesian.min.js.gz",
                   frozenset({"scatter", "bar", "pie", "box", "violin", "heatmap", "contour",
                              "histogram", "histogram2d", "histogram2dcontour", "image",
                              "scatterternary"})))
"""The plotly.js a page embeds (``templates/``), the first that has every trace type of its
figures: the official "basic" and "cartesian" distributions of plotly.js 4.1.1 (npm
``plotly.js-basic-dist-min`` and ``plotly.js-cartesian-dist-min``, MIT, see
``plotly.LICENSE``), gzip-compressed. The same release as the plotly Python package's full
bundle, which is embedded for any other trace type. The basic one (the paper report:
lines and bars) is a quarter of the full bundle's size and starts in a fifth of its time."""


@cache
def _bundle_gz(name: str | None) -> bytes:
    from importlib.resources import files

    if name is not None:
        try:
            return files("quadbench.report").joinpath("templates", name).read_bytes()
        except (FileNotFoundError, OSError):  # a source tree without it: the full one
            pass
    from plotly.offline import get_plotlyjs

    return gzip.compress(get_plotlyjs().encode(), 9, mtime=0)


def bundle_for(types: set[str] | frozenset[str]) -> str | None:
    """Return the file of :data:`PLOTLY_BUNDLES` a page with trace ``types`` embeds.

    None: none has them all, the page embeds the plotly package's full bundle.
    """
    return next((name for name, has in PLOTLY_BUNDLES if set(types) <= has), None)


def plotly_js_gz(types: set[str] | frozenset[str] = frozenset({"scatter", "bar"})) -> str:
    """Return the plotly.js a page with trace ``types`` embeds, gzip-compressed, in base64."""
    return _b64(bundle_for(types))


@cache
def _b64(name: str | None) -> str:
    return base64.b64encode(_bundle_gz(name)).decode()


def minmax_indices(x: Any, y: Any, columns: int, *, log_x: bool = False) -> np.ndarray:
    """Return the indices of the samples of a line that ``columns`` pixels can show.

    The x range is cut into ``columns`` equal buckets (equal in log10 x with ``log_x``) and
    each bucket keeps its first, smallest, largest and last sample, in x order (the
    "M4" reduction: drawn ``columns`` pixels wide, the line looks the same, and every
    bucket's extremes are kept exactly). Of a run of kept samples with one value only its
    ends are kept (a constant stretch costs two points), and the first gap (NaN) of each
    run of gaps is kept with its neighbours, so gaps stay gaps.

    A series of at most ``4 * columns`` samples, one whose x is not increasing or not
    finite (or not positive, with ``log_x``) is returned whole.

    Parameters
    ----------
    x, y : array_like (n,)
        The line's samples, x increasing.
    columns : int
        Pixel columns the line is drawn over.
    log_x : bool
        Whether the x axis is logarithmic.

    Returns
    -------
    ndarray of int (m,)
        Increasing indices into ``x`` and ``y``.
    """
    xa = np.asarray(x, dtype=float)
    ya = np.asarray(y, dtype=float)
    n = xa.size
    everything = np.arange(n)
    if n <= 4 * columns or ya.shape != xa.shape:
        return everything
    if log_x:
        if not np.all(xa > 0):
            return everything
        xa = np.log10(xa)
    if not np.all(np.isfinite(xa)) or np.any(np.diff(xa) < 0) or xa[-1] == xa[0]:
        return everything
    bucket = np.minimum(((xa - xa[0]) / (xa[-1] - xa[0]) * columns).astype(np.int64),
                        columns - 1)
    starts = np.concatenate([[0], np.flatnonzero(np.diff(bucket)) + 1])
    ends = np.append(starts[1:], n)
    gap = np.isnan(ya)
    low = np.where(gap, np.inf, ya)
    high = np.where(gap, -np.inf, ya)
    seg = np.repeat(np.arange(starts.size), ends - starts)

    def first_where(hit: np.ndarray) -> np.ndarray:
        w = np.flatnonzero(hit)
        _, first = np.unique(seg[w], return_index=True)
        out: np.ndarray = w[first]
        return out

    i_min = first_where(low == np.minimum.reduceat(low, starts)[seg])
    i_max = first_where(high == np.maximum.reduceat(high, starts)[seg])
    keep = [starts, ends - 1, i_min, i_max]
    if gap.any():
        opens = np.flatnonzero(gap & ~np.concatenate([[False], gap[:-1]]))
        closes = np.flatnonzero(~gap & np.concatenate([[False], gap[:-1]]))
        keep += [opens, np.maximum(opens - 1, 0), closes]
    idx = np.unique(np.concatenate(keep))
    v = ya[idx]
    flat = np.zeros(idx.size, dtype=bool)
    flat[1:-1] = (v[1:-1] == v[:-2]) & (v[1:-1] == v[2:])  # NaN == NaN is False: kept
    out: np.ndarray = idx[~flat]
    return out


class DataStore:
    """Numeric arrays shared by the figures of one page, written once each.

    Values are stored as float32 (seven significant digits: more than a hover label
    shows); index steps of decimated traces as uint16.
    """

    def __init__(self) -> None:
        self._index: dict[str, tuple[str, int, int]] = {}
        self._chunks: list[bytes] = []
        self._offset = 0
        self._arrays: dict[str, np.ndarray] = {}

    def _put(self, raw: bytes, kind: str, count: int) -> str:
        key = hashlib.blake2b(kind.encode() + raw, digest_size=9).hexdigest()
        if key not in self._index:
            self._arrays[key] = np.frombuffer(raw, dtype="<f4" if kind == "f4" else "<u2")
            pad = (-self._offset) % 4  # every float32 view starts on a 4-byte boundary
            if pad:
                self._chunks.append(b"\0" * pad)
                self._offset += pad
            self._index[key] = (kind, self._offset, count)
            self._chunks.append(raw)
            self._offset += len(raw)
        return key

    def ref(self, values: Any) -> dict[str, str]:
        """Store ``values`` (float32) and return the reference a trace puts in its place."""
        a = np.ascontiguousarray(np.asarray(values, dtype=np.float32)).ravel()
        return {"$ref": self._put(a.astype("<f4").tobytes(), "f4", a.size)}

    def take(self, values: Any, idx: np.ndarray) -> dict[str, Any]:
        """Store ``values[idx]`` as ``values`` (stored once) and the steps of ``idx``.

        For the x of a decimated trace: its time axis is shared by every trace drawn on
        it, and the increasing indices cost about a byte each once compressed. Without a
        step over 65535 (else the values themselves are stored).
        """
        idx = np.asarray(idx, dtype=np.int64)
        steps = np.diff(idx, prepend=0)
        if idx.size == np.asarray(values).size or steps.size == 0 or steps.max() > 0xFFFF \
                or steps.min() < 0:
            return self.ref(np.asarray(values)[idx])
        base = self.ref(values)["$ref"]
        key = self._put(steps.astype("<u2").tobytes(), "u2", steps.size)
        return {"$take": [base, key]}

    def values(self, ref: Any) -> np.ndarray:
        """Return the numbers a reference (``$ref`` or ``$take``) or a plain list stands for."""
        if isinstance(ref, dict) and "$ref" in ref:
            return self._arrays[ref["$ref"]].astype(float)
        if isinstance(ref, dict) and "$take" in ref:
            base, steps = ref["$take"]
            return self._arrays[base].astype(float)[np.cumsum(self._arrays[steps])]
        return np.asarray([np.nan if v is None else v for v in ref], dtype=float)

    def blob(self) -> bytes:
        """Return the stored arrays as one buffer (the offsets of :meth:`index`)."""
        return b"".join(self._chunks)

    def index(self) -> dict[str, list[Any]]:
        """Return ``{key: [kind, byte offset, count]}`` (kind ``f4`` or ``u2``)."""
        return {k: list(v) for k, v in self._index.items()}

    def to_json(self) -> str:
        """Return the store as JSON: the index and the gzip-compressed buffer in base64."""
        packed = base64.b64encode(gzip.compress(self.blob(), 9, mtime=0)).decode()
        return json.dumps({"index": self.index(), "gz": packed}, separators=(",", ":"))

    @property
    def nbytes(self) -> int:
        """Size of the uncompressed buffer [bytes]."""
        return self._offset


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
        types = {str(t.get("type", "scatter")) for spec in self.specs.values()
                 for t in spec.get("data", [])}
        return (f'<script id="qb-plotly" type="application/gzip;base64">'
                f"{plotly_js_gz(types)}</script>\n"
                f'<script id="qb-data" type="application/json">{self.store.to_json()}'
                f"</script>\n"
                f'<script id="qb-specs" type="application/json">{self.specs_json()}</script>\n'
                f"<script>{page_script()}</script>")


def page_script() -> str:
    """Return the page's own JavaScript: unpack, render, count, adapt, toggle controllers."""
    classes = json.dumps([list(c) for c in WIDTH_CLASSES])
    return r"""
(function () {
  "use strict";
  var WIDTH_CLASSES = """ + classes + r""";
  var timing = {figures: {}, script: Math.round(performance.now())};
  var specs = JSON.parse(document.getElementById("qb-specs").textContent);
  var divs = Array.prototype.slice.call(document.querySelectorAll("div.plot[data-fig]"));
  var total = divs.length, rendered = 0, views = {}, hidden = {};
  function now() { return Math.round(performance.now()); }
  function report() {
    document.body.setAttribute("data-figures-rendered", rendered + "/" + total);
  }
  function bytesOf(b64) {
    if (Uint8Array.fromBase64) return Uint8Array.fromBase64(b64);  // native, 2025 browsers
    var bin = atob(b64), out = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }
  function gunzip(b64) {
    // the browser's own inflater: nothing is fetched (a Blob's stream is local)
    var stream = new Blob([bytesOf(b64)]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Response(stream).arrayBuffer();
  }
  function decodeStore(buf, index) {
    Object.keys(index).forEach(function (k) {
      var e = index[k];
      views[k] = e[0] === "f4" ? new Float32Array(buf, e[1], e[2])
                               : new Uint16Array(buf, e[1], e[2]);
    });
  }
  function take(base, steps) {
    var src = views[base], s = views[steps], out = new Float32Array(s.length), j = 0;
    for (var i = 0; i < s.length; i++) { j += s[i]; out[i] = src[j]; }
    return out;
  }
  function resolve(v) {
    if (Array.isArray(v)) return v.map(resolve);
    if (v && typeof v === "object") {
      if (typeof v["$ref"] === "string") return views[v["$ref"]];
      if (Array.isArray(v["$take"])) return take(v["$take"][0], v["$take"][1]);
      var out = {};
      for (var k in v) out[k] = resolve(v[k]);
      return out;
    }
    return v;
  }
  function merge(base, patch) {
    // a variant replaces what it names: one level deep into objects (axes, margin, legend)
    var out = {}, k;
    for (k in base) out[k] = base[k];
    for (k in patch) {
      var p = patch[k], b = base[k];
      if (p && b && typeof p === "object" && typeof b === "object" && !Array.isArray(p) &&
          !Array.isArray(b)) {
        var o = {}, j;
        for (j in b) o[j] = b[j];
        for (j in p) o[j] = p[j];
        out[k] = o;
      } else out[k] = p;
    }
    return out;
  }
  function widthClass(div) {
    var w = div.getBoundingClientRect().width;
    for (var i = 0; i < WIDTH_CLASSES.length; i++) {
      if (w < WIDTH_CLASSES[i][1]) return WIDTH_CLASSES[i][0];
    }
    return "wide";
  }
  function layoutFor(spec, cls) {
    var v = spec.variants || {};
    var order = cls === "narrow" ? ["narrow", "medium"] : cls === "medium" ? ["medium"] : [];
    for (var i = 0; i < order.length; i++) {
      if (v[order[i]]) return {cls: order[i], layout: merge(spec.layout, v[order[i]])};
    }
    return {cls: "wide", layout: spec.layout};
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
  function draw(div, first) {
    var id = div.getAttribute("data-fig"), spec = specs[id];
    var pick = layoutFor(spec, widthClass(div)), t0 = now();
    div.setAttribute("data-layout", pick.cls);
    if (pick.layout.height) div.style.minHeight = pick.layout.height + "px";
    // drawn again (another width class): the same trace objects, so what the reader
    // toggled stays toggled
    var data = div._qbData || resolve(spec.data);
    div._qbData = data;
    var call = first ? Plotly.newPlot : Plotly.react;
    return call(div, data, resolve(pick.layout), spec.config).then(function (gd) {
      timing.figures[id] = now() - t0;
      return gd;
    });
  }
  function renderOne(i) {
    if (i >= divs.length) {
      timing.done = now();
      document.body.setAttribute("data-figures-done", "true");
      return;
    }
    var div = divs[i];
    draw(div, true).then(function (gd) {
      return applyHidden(gd).then(function () {
        if (gd.querySelector(".main-svg")) {
          rendered += 1;
          div.setAttribute("data-rendered", "1");
        }
        report();
      });
    }).catch(function (err) {
      console.error("figure " + div.getAttribute("data-fig") + ": " + err);
    }).then(function () {
      // the page is laid out and painted between slices of about 100 ms, not after every
      // figure (each of those passes costs as much as drawing a small figure)
      if (now() - sliceStart < 100) { renderOne(i + 1); return; }
      setTimeout(function () { sliceStart = now(); renderOne(i + 1); }, 0);
    });
  }
  var sliceStart = 0;
  var resizing = null;
  function onResize() {
    // a box that changed width class is drawn again with that class's layout
    if (resizing) clearTimeout(resizing);
    resizing = setTimeout(function () {
      divs.forEach(function (d) {
        if (d.getAttribute("data-rendered") &&
            layoutFor(specs[d.getAttribute("data-fig")], widthClass(d)).cls !==
            d.getAttribute("data-layout")) draw(d, false);
      });
    }, 150);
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
                      renderedCount: function () { return rendered; }, timing: timing};
  report();
  function fail(err) {
    console.error("the figures could not be unpacked: " + err);
    divs.forEach(function (d) {
      d.textContent = "This figure needs a browser that can decompress (DecompressionStream: " +
        "Chrome 80, Firefox 113, Safari 16.4 or later).";
    });
    document.body.setAttribute("data-figures-done", "true");
  }
  if (typeof DecompressionStream === "undefined") { fail("no DecompressionStream"); return; }
  var store = JSON.parse(document.getElementById("qb-data").textContent);
  var lib = document.getElementById("qb-plotly");
  timing.parsed = now();
  Promise.all([gunzip(lib.textContent), gunzip(store.gz)]).then(function (bufs) {
    timing.unpacked = now();
    decodeStore(bufs[1], store.index);
    var s = document.createElement("script");
    s.textContent = new TextDecoder().decode(bufs[0]);
    document.head.appendChild(s);  // runs at once: window.Plotly
    timing.plotly = now();
    window.addEventListener("resize", onResize);
    sliceStart = now();
    renderOne(0);
  }).catch(fail);
})();
"""
