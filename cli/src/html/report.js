// The report's charts, read off and zoomed: hover shows each curve's value at the nearest
// point of the panel under the pointer; a drag across a plot zooms every panel of its chart on
// that band of x, a double-click shows it all again. The SVG is complete without this script.
(function () {
  "use strict";
  var SVGNS = "http://www.w3.org/2000/svg";
  var LABEL_ROOM = 46;

  function scale(el, axis) {
    var get = function (k) { return parseFloat(el.getAttribute("data-" + axis + k)); };
    return { log: el.getAttribute("data-" + axis + "log") === "1", lo: get("lo"), hi: get("hi"), p0: get("px0"), p1: get("px1") };
  }

  function toValue(s, px) {
    var t = (px - s.p0) / (s.p1 - s.p0);
    if (s.log) {
      var a = Math.log10(s.lo), b = Math.log10(s.hi);
      return Math.pow(10, a + t * (b - a));
    }
    return s.lo + t * (s.hi - s.lo);
  }

  function toPixel(s, v) {
    var a = s.log ? Math.log10(s.lo) : s.lo, b = s.log ? Math.log10(s.hi) : s.hi;
    var w = s.log ? Math.log10(v) : v;
    return s.p0 + (w - a) / (b - a) * (s.p1 - s.p0);
  }

  function format(v) {
    if (!isFinite(v)) { return String(v); }
    var a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e4)) { return v.toExponential(3); }
    return String(Number(v.toPrecision(4)));
  }

  function values(line) {
    if (!line._values) {
      var text = (line.getAttribute("data-xy") || "").trim();
      var numbers = text ? text.split(/\s+/).map(Number) : [];
      var xs = [], ys = [];
      for (var k = 0; k + 1 < numbers.length; k += 2) { xs.push(numbers[k]); ys.push(numbers[k + 1]); }
      line._values = { x: xs, y: ys };
    }
    return line._values;
  }

  function nearest(xs, x) {
    var lo = 0, hi = xs.length - 1;
    if (hi < 0) { return -1; }
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (xs[mid] < x) { lo = mid; } else { hi = mid; }
    }
    return Math.abs(xs[lo] - x) <= Math.abs(xs[hi] - x) ? lo : hi;
  }

  function Chart(svg) {
    this.svg = svg;
    this.x = scale(svg, "x");
    this.readout = svg.parentNode.querySelector(".readout");
    this.panels = Array.prototype.map.call(svg.querySelectorAll("g.panel"), function (g) {
      return { g: g, y: scale(g, "y"), lines: g.querySelectorAll("polyline.series") };
    });
    this.zoom = { s: 1, t: 0 };
    this.drag = null;
    this.layout();
    var self = this;
    svg.addEventListener("mousemove", function (e) { self.move(e); });
    svg.addEventListener("mouseleave", function () { self.hide(); });
    svg.addEventListener("mousedown", function (e) { self.down(e); });
    svg.addEventListener("mouseup", function (e) { self.up(e); });
    svg.addEventListener("dblclick", function () { self.setZoom(1, 0); });
  }

  Chart.prototype.point = function (e) {
    var p = this.svg.createSVGPoint();
    p.x = e.clientX; p.y = e.clientY;
    return p.matrixTransform(this.svg.getScreenCTM().inverse());
  };

  Chart.prototype.panelAt = function (y) {
    for (var k = 0; k < this.panels.length; k++) {
      var p = this.panels[k];
      if (y >= p.y.p1 && y <= p.y.p0) { return p; }
    }
    return null;
  };

  // The unzoomed SVG x of a pointer at `px`.
  Chart.prototype.unzoomed = function (px) { return (px - this.zoom.t) / this.zoom.s; };

  Chart.prototype.move = function (e) {
    var p = this.point(e);
    if (this.drag) { this.drawSelection(p.x); }
    var panel = this.panelAt(p.y);
    if (!panel || p.x < this.x.p0 || p.x > this.x.p1) { this.hide(); return; }
    var x = toValue(this.x, this.unzoomed(p.x));
    var quantity = this.svg.getAttribute("data-quantity"), xunit = this.svg.getAttribute("data-unit");
    var unit = panel.g.getAttribute("data-unit");
    var rows = [], at = x;
    this.clearDots();
    for (var k = 0; k < panel.lines.length; k++) {
      var line = panel.lines[k], v = values(line), i = nearest(v.x, x);
      if (i < 0) { continue; }
      if (k === 0) { at = v.x[i]; }
      rows.push(line.getAttribute("data-label") + ": " + format(v.y[i]) + " " + unit);
      this.dot(panel, v.x[i], v.y[i], line.getAttribute("stroke"));
    }
    var text = quantity + " " + format(at) + " " + xunit + "\n" + rows.join("\n");
    this.show(panel, p, text);
  };

  Chart.prototype.dot = function (panel, x, y, colour) {
    var c = document.createElementNS(SVGNS, "circle");
    c.setAttribute("class", "hover-dot");
    c.setAttribute("cx", toPixel(this.x, x) * this.zoom.s + this.zoom.t);
    c.setAttribute("cy", toPixel(panel.y, y));
    c.setAttribute("r", 3.5);
    c.setAttribute("fill", colour);
    panel.g.appendChild(c);
  };

  Chart.prototype.clearDots = function () {
    var dots = this.svg.querySelectorAll(".hover-dot");
    for (var k = 0; k < dots.length; k++) { dots[k].parentNode.removeChild(dots[k]); }
  };

  Chart.prototype.show = function (panel, p, text) {
    var cursor = panel.g.querySelector(".cursor");
    cursor.setAttribute("x1", p.x); cursor.setAttribute("x2", p.x);
    cursor.setAttribute("y1", panel.y.p1); cursor.setAttribute("y2", panel.y.p0);
    cursor.removeAttribute("hidden");
    this.readout.textContent = text;
    this.readout.hidden = false;
    var box = this.svg.getBoundingClientRect(), scaleX = box.width / this.svg.viewBox.baseVal.width;
    var left = p.x * scaleX + 14, top = panel.y.p1 * scaleX + 4;
    if (left + this.readout.offsetWidth > box.width) { left = p.x * scaleX - this.readout.offsetWidth - 14; }
    this.readout.style.left = left + "px";
    this.readout.style.top = top + "px";
  };

  Chart.prototype.hide = function () {
    this.readout.hidden = true;
    this.clearDots();
    var cursors = this.svg.querySelectorAll(".cursor");
    for (var k = 0; k < cursors.length; k++) { cursors[k].setAttribute("hidden", ""); }
  };

  Chart.prototype.down = function (e) {
    var p = this.point(e);
    if (p.x < this.x.p0 || p.x > this.x.p1 || !this.panelAt(p.y)) { return; }
    this.drag = { from: p.x };
    e.preventDefault();
  };

  Chart.prototype.drawSelection = function (px) {
    var rect = this.svg.querySelector(".selection");
    if (!rect) {
      rect = document.createElementNS(SVGNS, "rect");
      rect.setAttribute("class", "selection");
      this.svg.appendChild(rect);
    }
    var a = Math.max(this.x.p0, Math.min(this.drag.from, px)), b = Math.min(this.x.p1, Math.max(this.drag.from, px));
    var first = this.panels[0].y, last = this.panels[this.panels.length - 1].y;
    rect.setAttribute("x", a); rect.setAttribute("width", b - a);
    rect.setAttribute("y", first.p1); rect.setAttribute("height", last.p0 - first.p1);
  };

  Chart.prototype.up = function (e) {
    if (!this.drag) { return; }
    var from = this.drag.from, to = this.point(e).x;
    this.drag = null;
    var rect = this.svg.querySelector(".selection");
    if (rect) { rect.parentNode.removeChild(rect); }
    if (Math.abs(to - from) < 6) { return; }
    var a = this.unzoomed(Math.max(this.x.p0, Math.min(from, to)));
    var b = this.unzoomed(Math.min(this.x.p1, Math.max(from, to)));
    var s = (this.x.p1 - this.x.p0) / (b - a);
    this.setZoom(s, this.x.p0 - a * s);
  };

  Chart.prototype.setZoom = function (s, t) {
    this.zoom = { s: s, t: t };
    var groups = this.svg.querySelectorAll("g.zoomed");
    for (var k = 0; k < groups.length; k++) {
      groups[k].setAttribute("transform", s === 1 && t === 0 ? "" : "translate(" + t + " 0) scale(" + s + " 1)");
    }
    this.hide();
    this.layout();
  };

  // Tick and mark labels follow the zoom; tick labels are shown by rank as room allows.
  Chart.prototype.layout = function () {
    var self = this, shown = [];
    var labels = Array.prototype.slice.call(this.svg.querySelectorAll("[data-px]"));
    labels.forEach(function (el) {
      var px = parseFloat(el.getAttribute("data-px")) * self.zoom.s + self.zoom.t;
      var inside = px >= self.x.p0 - 0.5 && px <= self.x.p1 + 0.5;
      var offset = !el.classList.contains("mark-label") ? 0 : el.classList.contains("end") ? -3 : 3;
      el.setAttribute("x", px + offset);
      el.style.display = inside ? "" : "none";
      el._px = px; el._inside = inside;
    });
    var ticks = labels.filter(function (el) { return el.classList.contains("xtick"); });
    ticks.forEach(function (el) { el.style.display = "none"; });
    // A rank is labelled whole or not at all, so that the labels stay evenly spaced.
    for (var r = 0; r < 3; r++) {
      var these = ticks.filter(function (el) { return el._inside && rank(el) === r; });
      var px = these.map(function (el) { return el._px; });
      var all = shown.concat(px).sort(function (a, b) { return a - b; });
      var fits = all.every(function (v, k) { return k === 0 || v - all[k - 1] >= LABEL_ROOM; });
      if (!fits && r > 0) { break; }
      these.forEach(function (el) { el.style.display = "inline"; });
      shown = all;
    }
  };

  function rank(el) { return el.classList.contains("rank0") ? 0 : el.classList.contains("rank1") ? 1 : 2; }

  var charts = document.querySelectorAll("svg.chart-svg");
  for (var k = 0; k < charts.length; k++) { new Chart(charts[k]); }
})();
