// webviz's few lines in the page (served with viser's client; see webviz/ui/client.py).
(function () {
  "use strict";
  // 1. Arrow keys on a focused slider move the slider, not the camera: viser's camera listens
  //    on the document and skips only <input>s; stop the key on its way up, after the slider.
  document.documentElement.addEventListener("keydown", function (e) {
    var t = e.target;
    if (t && t.getAttribute && t.getAttribute("role") === "slider") e.stopPropagation();
  });

  // 2. The plots' time cursor. The server writes the playback time into one small element
  //    (data-webviz-time, on the plots panel); every uPlot chart of the plots panel puts its
  //    cursor there, so only a number crosses the wire per frame.
  var shownT = null;
  function charts() {
    var tp = window.__viserTestpoints;
    return tp && tp.uplots ? Object.values(tp.uplots) : [];
  }
  function place(t) {
    charts().forEach(function (c) {
      var u = c.chart;
      if (!u || !u.data || !u.data[0] || !u.data[0].length) return;
      var left = u.valToPos(t, "x");
      if (!isFinite(left)) return;
      if (u.__webvizLeft !== left || u.__webvizData !== u.data) {
        u.__webvizLeft = left;
        u.__webvizData = u.data;
        u.setCursor({ left: left, top: Math.max(1, u.bbox.height / devicePixelRatio / 2) });
      }
    });
  }
  // The cursor moves as soon as the time arrives (a MutationObserver on the clock element),
  // not only at the page's next animation frame: a busy page (software WebGL) may draw
  // fewer frames than the server sends times.
  var clock = null;
  var observer = new MutationObserver(update);
  function update() {
    var el = document.querySelector("[data-webviz-time]");
    if (!el) return;
    if (el !== clock) {
      clock = el;
      observer.disconnect();
      var box = el.parentElement && el.parentElement.parentElement;
      if (box) observer.observe(box, { childList: true, subtree: true, attributes: true });
    }
    var t = parseFloat(el.getAttribute("data-webviz-time"));
    if (isFinite(t) && t !== window.__webvizCursorTime) {
      window.__webvizCursorTime = t;
      window.__webvizCursorUpdates = (window.__webvizCursorUpdates || 0) + 1;
      place(t);
    } else if (isFinite(t)) {
      place(t); // new chart data: the same time, new positions
    }
  }
  setInterval(update, 100); // (finds the clock again after a reconnect or a new panel)

  // 3. Compact legends: one row per axis with its value at the cursor; the limit lines
  //    (labelled "limit": dashed, explained above the plots) and the time need no row.
  var style = document.createElement("style");
  style.textContent =
    ".u-legend{font-size:10.5px;line-height:1.1}.u-legend .u-series{padding:0 4px}" +
    ".u-legend .u-series.webviz-hidden{display:none}.u-title{font-size:12px!important}";
  document.head.appendChild(style);
  function tidyLegends() {
    document.querySelectorAll(".u-legend .u-series").forEach(function (row) {
      var label = row.querySelector(".u-label");
      var text = label ? label.textContent.trim() : "";
      var hide = text === "limit" || text === "t (s)";
      if (hide !== row.classList.contains("webviz-hidden")) row.classList.toggle("webviz-hidden", hide);
    });
  }
  setInterval(tidyLegends, 250);

  // 4. viser's upload button says "File uploaded successfully." when the bytes have arrived,
  //    before webviz has read them; webviz's own notification says whether it accepted them.
  new MutationObserver(function () {
    document.querySelectorAll(".mantine-Notification-root").forEach(function (n) {
      if (n.textContent.indexOf("File uploaded successfully.") >= 0) n.style.display = "none";
    });
  }).observe(document.documentElement, { childList: true, subtree: true });
})();
