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
