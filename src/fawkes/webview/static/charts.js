/* fawkes-py web view: a small line chart on a canvas (no libraries). */
"use strict";

const CHART_COLORS = ["#2d5d7b", "#e4572e", "#2e9e5b", "#f2a541", "#7b4b94", "#17becf",
  "#8c564b", "#d62728", "#7f7f7f", "#bcbd22"];

class LineChart {
  /* A time series chart: push(series, t, value) adds points (t in seconds); points older
     than `window` seconds are dropped; the chart redraws at most once per animation frame. */
  constructor(canvas, opts) {
    this.canvas = canvas;
    this.window = (opts && opts.window) || 60;
    this.unit = (opts && opts.unit) || "";
    this.series = [];
    this.names = new Map();
    this.pending = false;
    this.maxPoints = 2000;
  }

  seriesIndex(name) {
    if (!this.names.has(name)) {
      this.names.set(name, this.series.length);
      this.series.push({ name: name, color: CHART_COLORS[this.series.length % CHART_COLORS.length], t: [], v: [] });
    }
    return this.names.get(name);
  }

  push(name, t, value) {
    if (typeof value !== "number" || !isFinite(value)) return;
    const s = this.series[this.seriesIndex(name)];
    s.t.push(t);
    s.v.push(value);
    const cut = t - this.window;
    let drop = 0;
    while (drop < s.t.length && s.t[drop] < cut) drop++;
    if (s.t.length - drop > this.maxPoints) drop = s.t.length - this.maxPoints;
    if (drop > 0) { s.t.splice(0, drop); s.v.splice(0, drop); }
    this.schedule();
  }

  schedule() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => { this.pending = false; this.draw(); });
  }

  draw() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(50, c.clientWidth), h = Math.max(50, c.clientHeight);
    if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) {
      c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
    }
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    let tmax = -Infinity, vmin = Infinity, vmax = -Infinity;
    for (const s of this.series) {
      for (let i = 0; i < s.t.length; i++) {
        if (s.t[i] > tmax) tmax = s.t[i];
        if (s.v[i] < vmin) vmin = s.v[i];
        if (s.v[i] > vmax) vmax = s.v[i];
      }
    }
    const left = 56, right = 10, top = 18, bottom = 20;
    g.font = "11px sans-serif";
    g.strokeStyle = "#d8d8d0";
    g.fillStyle = "#6b7280";
    g.strokeRect(left, top, w - left - right, h - top - bottom);
    if (!isFinite(tmax)) { g.fillText("waiting for data…", left + 8, top + 16); return; }
    if (vmin === vmax) { vmin -= 1; vmax += 1; }
    const pad = (vmax - vmin) * 0.08;
    vmin = vmin >= 0 && vmin - pad < 0 ? 0 : vmin - pad;
    vmax += pad;
    const t0 = tmax - this.window;
    const px = (t) => left + (t - t0) / this.window * (w - left - right);
    const py = (v) => top + (1 - (v - vmin) / (vmax - vmin)) * (h - top - bottom);
    // grid and labels
    for (let k = 0; k <= 4; k++) {
      const v = vmin + (vmax - vmin) * k / 4;
      const y = py(v);
      g.strokeStyle = "#eeeeea";
      g.beginPath(); g.moveTo(left, y); g.lineTo(w - right, y); g.stroke();
      g.fillStyle = "#6b7280";
      g.fillText(formatNumber(v) + this.unit, 2, y + 4);
    }
    g.fillText("-" + this.window + " s", left, h - 5);
    g.fillText("now", w - right - 22, h - 5);
    // series
    let lx = left + 4;
    for (const s of this.series) {
      g.strokeStyle = s.color;
      g.lineWidth = 1.5;
      g.beginPath();
      for (let i = 0; i < s.t.length; i++) {
        const x = px(s.t[i]), y = py(s.v[i]);
        if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
      }
      g.stroke();
      g.fillStyle = s.color;
      g.fillRect(lx, 4, 10, 8);
      g.fillStyle = "#1f2328";
      const label = s.name + (s.v.length ? " " + formatNumber(s.v[s.v.length - 1]) : "");
      g.fillText(label, lx + 13, 12);
      lx += g.measureText(label).width + 26;
    }
    g.lineWidth = 1;
  }
}

function formatNumber(v) {
  if (typeof v !== "number") return String(v);
  const a = Math.abs(v);
  if (a !== 0 && (a < 0.001 || a >= 1e6)) return v.toExponential(2);
  if (a >= 100) return v.toFixed(0);
  if (a >= 1) return v.toFixed(2);
  return v.toFixed(3);
}

class PolarChart {
  /* The ranges of a laser scan around the sensor: beam i of n at i·360°/n from the front
     (drawn upwards), counter-clockwise unless `clockwise`; a range of 0 is no return. */
  constructor(canvas) {
    this.canvas = canvas;
    this.ranges = [];
    this.clockwise = false;
    this.pending = false;
  }

  set(ranges, clockwise) {
    this.ranges = Array.isArray(ranges) ? ranges : [];
    this.clockwise = !!clockwise;
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => { this.pending = false; this.draw(); });
  }

  /* The canvas position (CSS pixels) of beam i at range r, for tests and the drawing. */
  point(i, r) {
    const n = this.ranges.length || 1;
    const a = (i * 2 * Math.PI) / n * (this.clockwise ? -1 : 1);
    return [this.cx - Math.sin(a) * r * this.scale, this.cy - Math.cos(a) * r * this.scale];
  }

  draw() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(100, c.clientWidth), h = Math.max(100, c.clientHeight);
    if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) {
      c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
    }
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    const valid = this.ranges.filter((r) => typeof r === "number" && isFinite(r) && r > 0);
    const max = niceCeil(valid.length ? Math.max(...valid) : 1);
    this.cx = w / 2; this.cy = h / 2;
    const radius = Math.min(w, h) / 2 - 18;
    this.scale = radius / max;
    this.max = max;
    // rings and spokes
    g.strokeStyle = "#d8d8d0"; g.fillStyle = "#6b7280"; g.lineWidth = 1;
    g.font = "11px system-ui, sans-serif"; g.textAlign = "left"; g.textBaseline = "bottom";
    for (let k = 1; k <= 4; k++) {
      const rr = (max * k) / 4;
      g.beginPath(); g.arc(this.cx, this.cy, rr * this.scale, 0, 2 * Math.PI); g.stroke();
      const lr = rr * this.scale;  // labels between two spokes, clear of the angle labels
      g.fillText(formatNumber(rr) + " m", this.cx + lr * 0.38 + 2, this.cy - lr * 0.92 - 1);
    }
    g.textAlign = "center"; g.textBaseline = "middle";
    for (let deg = 0; deg < 360; deg += 45) {
      const a = (deg * Math.PI) / 180 * (this.clockwise ? -1 : 1);
      const x = this.cx - Math.sin(a) * (radius + 10), y = this.cy - Math.cos(a) * (radius + 10);
      g.beginPath(); g.moveTo(this.cx, this.cy);
      g.lineTo(this.cx - Math.sin(a) * radius, this.cy - Math.cos(a) * radius); g.stroke();
      g.fillText(deg + "°", x, y);
    }
    // the scan: an outline through the returns, and a dot per return
    g.strokeStyle = "rgba(228, 87, 46, 0.45)"; g.beginPath();
    let started = false;
    this.ranges.forEach((r, i) => {
      if (!(r > 0) || !isFinite(r)) { started = false; return; }
      const [x, y] = this.point(i, r);
      if (started) g.lineTo(x, y); else g.moveTo(x, y);
      started = true;
    });
    g.stroke();
    g.fillStyle = "#e4572e";
    this.ranges.forEach((r, i) => {
      if (!(r > 0) || !isFinite(r)) return;
      const [x, y] = this.point(i, r);
      g.fillRect(x - 1.5, y - 1.5, 3, 3);
    });
    // the sensor, facing up
    g.fillStyle = "#2d5d7b"; g.beginPath();
    g.moveTo(this.cx, this.cy - 8); g.lineTo(this.cx - 5, this.cy + 5); g.lineTo(this.cx + 5, this.cy + 5);
    g.closePath(); g.fill();
  }
}

/* The smallest of 1, 2, 5 × 10^k that is at least v. */
function niceCeil(v) {
  if (!(v > 0)) return 1;
  const p = Math.pow(10, Math.floor(Math.log10(v)));
  for (const m of [1, 2, 5, 10]) if (m * p >= v) return m * p;
  return 10 * p;
}
