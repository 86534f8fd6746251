// numbers are never broken across lines: a cell that is one number (with its unit or mark)
// gets td.num, a number inside a sentence a span.nb (both white-space: nowrap in the CSS)
(function () {
  var t0 = performance.now();
  var whole = /^[−+-]?(?:\d[\d.,]*|\.\d+)(?:e[−+-]?\d+)?(?:\s?(?:%|[A-Za-zµ·²]+))?[*†]?$/;
  // only numbers a line may break inside: an exponent (2.5e-13) or a range (1.5–3)
  var part = /[−+-]?\d[\d.,]*(?:e[−+-]\d+|[–-]\d[\d.,]*(?:e[−+-]?\d+)?)[*†]?/g;
  document.querySelectorAll("td, th").forEach(function (cell) {
    var text = cell.textContent.trim();
    if (!text) return;
    if (whole.test(text) || /^\[[^\]]*\]$|^[\d.e−+-]+\s?[–-]\s?[\d.e−+-]+$/.test(text)) {
      cell.classList.add("num");
      return;
    }
    var walker = document.createTreeWalker(cell, NodeFilter.SHOW_TEXT), nodes = [], n;
    while ((n = walker.nextNode())) nodes.push(n);
    nodes.forEach(function (node) {
      var s = node.nodeValue, last = 0, frag = null, m;
      part.lastIndex = 0;
      while ((m = part.exec(s))) {
        frag = frag || document.createDocumentFragment();
        frag.appendChild(document.createTextNode(s.slice(last, m.index)));
        var span = document.createElement("span");
        span.className = "nb";
        span.textContent = m[0];
        frag.appendChild(span);
        last = m.index + m[0].length;
      }
      if (frag) {
        frag.appendChild(document.createTextNode(s.slice(last)));
        node.parentNode.replaceChild(frag, node);
      }
    });
  });
  if (window.quadbench) window.quadbench.timing.tables = Math.round(performance.now() - t0);
})();

document.querySelectorAll("table.sortable").forEach(function (table) {
  table.querySelectorAll("th.sort").forEach(function (th, col) {
    th.addEventListener("click", function () {
      var body = table.tBodies[0], rows = Array.prototype.slice.call(body.rows);
      var idx = th.cellIndex, asc = th.getAttribute("data-asc") !== "1";
      rows.sort(function (a, b) {
        var x = parseFloat(a.cells[idx].getAttribute("data-v")),
            y = parseFloat(b.cells[idx].getAttribute("data-v"));
        if (isNaN(x)) x = Infinity; if (isNaN(y)) y = Infinity;
        return asc ? x - y : y - x;
      });
      rows.forEach(function (r) { body.appendChild(r); });
      th.setAttribute("data-asc", asc ? "1" : "0");
    });
  });
});

// lets a headless browser report that every embedded image decoded
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  document.body.setAttribute("data-images-loaded", ok + "/" + imgs.length);
});
