/* The Skills page: polls /api/skiller, draws each call's state machine (active state
   highlighted), the transition trace, and sends skill strings with the web view's token. */
"use strict";

const TOKEN_KEY = "fawkes-webview-token";
const SVG_NS = "http://www.w3.org/2000/svg";
let lastJson = "";

function token() {
  const m = location.hash.match(/token=([^&]+)/);
  if (m) {
    try { localStorage.setItem(TOKEN_KEY, decodeURIComponent(m[1])); } catch (e) { /* none */ }
    return decodeURIComponent(m[1]);
  }
  try { return localStorage.getItem(TOKEN_KEY) || ""; } catch (e) { return ""; }
}

async function api(method, path, body) {
  const headers = { "Content-Type": "application/json" };
  const t = token();
  if (t) headers["Authorization"] = "Bearer " + t;
  let resp;
  try {
    resp = await fetch(path, { method: method, headers: headers,
      body: body === undefined ? undefined : JSON.stringify(body) });
  } catch (e) {
    return { ok: false, status: 0, data: { error: "no connection: " + e } };
  }
  let data = null;
  try { data = await resp.json(); } catch (e) { data = { error: "HTTP " + resp.status }; }
  return { ok: resp.ok, status: resp.status, data: data };
}

function svg(tag, attrs, text) {
  const e = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, String(v));
  if (text !== undefined) e.textContent = text;
  return e;
}

function td(text, cls) {
  const e = document.createElement("td");
  e.textContent = text;
  if (cls) e.className = cls;
  return e;
}

/* Columns by breadth-first distance from the start state; FINAL and FAILED last. */
function layout(graph) {
  const level = new Map();
  const start = graph.start;
  const out = new Map();
  for (const t of graph.transitions) {
    if (!out.has(t.src)) out.set(t.src, []);
    out.get(t.src).push(t.dst);
  }
  const queue = [start];
  level.set(start, 0);
  while (queue.length) {
    const s = queue.shift();
    for (const d of out.get(s) || []) {
      if (!level.has(d) && d !== "FINAL" && d !== "FAILED") {
        level.set(d, level.get(s) + 1);
        queue.push(d);
      }
    }
  }
  let maxLevel = 0;
  for (const s of graph.states) {
    if (s.kind === "final" || s.kind === "failed") continue;
    if (!level.has(s.name)) level.set(s.name, 0);
    maxLevel = Math.max(maxLevel, level.get(s.name));
  }
  level.set("FINAL", maxLevel + 1);
  level.set("FAILED", maxLevel + 1);
  const rows = new Map();
  const pos = new Map();
  for (const s of graph.states) {
    const l = level.get(s.name);
    const r = rows.get(l) || 0;
    rows.set(l, r + 1);
    pos.set(s.name, { x: 20 + l * 250, y: 20 + r * 80 });
  }
  const height = 40 + Math.max(...rows.values()) * 80;
  return { pos: pos, width: 60 + (maxLevel + 2) * 250, height: height };
}

const W = 130, H = 34;

function drawGraph(title, graph, active, taken) {
  const { pos, width, height } = layout(graph);
  const box = document.createElement("div");
  box.className = "graph";
  const head = document.createElement("div");
  head.className = "graph-title";
  head.textContent = title;
  box.append(head);
  const root = svg("svg", { class: "fsm", width: width, height: height, "data-skill": title });
  const defs = svg("defs");
  const marker = svg("marker", { id: "arrow-" + title, viewBox: "0 0 10 10", refX: 10, refY: 5,
    markerWidth: 7, markerHeight: 7, orient: "auto-start-reverse" });
  marker.append(svg("path", { d: "M 0 0 L 10 5 L 0 10 z" }));
  defs.append(marker);
  root.append(defs);
  const groups = new Map();  // parallel transitions: one arrow, their labels stacked
  for (const t of graph.transitions) {
    const key = t.src + ">" + t.dst;
    if (!groups.has(key)) groups.set(key, { src: t.src, dst: t.dst, labels: [] });
    groups.get(key).labels.push(t.label);
  }
  for (const [key, e] of groups) {
    const a = pos.get(e.src), b = pos.get(e.dst);
    if (!a || !b) continue;
    const g = svg("g", { class: "edge" + (taken.has(key) ? " taken" : ""),
      "data-src": e.src, "data-dst": e.dst });
    let x1 = a.x + W, y1 = a.y + H / 2, x2 = b.x, y2 = b.y + H / 2;
    const back = b.x <= a.x;
    if (back) { x1 = a.x + W / 2; y1 = a.y + H; x2 = b.x + W / 2; y2 = b.y + H; }
    const bend = back ? 30 : 0;
    const mx = (x1 + x2) / 2, my = (y1 + y2) / 2 + bend;
    g.append(svg("path", { d: `M ${x1} ${y1} Q ${mx} ${my} ${x2} ${y2}`,
      "marker-end": `url(#arrow-${title})` }));
    // level edges: labels above the arrow; edges to another row: left of it, going down
    const level = y1 === y2 && !back;
    const lx = level ? mx : mx - 6;
    const ly = level ? y1 - 4 - 11 * (e.labels.length - 1) : (y1 + y2) / 2 + bend / 2 + 2;
    const text = svg("text", { x: lx, y: ly, class: level ? "" : "side" });
    e.labels.forEach((label, i) => {
      text.append(svg("tspan", { x: lx, dy: i === 0 ? 0 : 11 }, label));
    });
    g.append(text);
    root.append(g);
  }
  for (const s of graph.states) {
    const p = pos.get(s.name);
    const cls = ["node", s.kind, s.name === active ? "active" : ""].join(" ").trim();
    const g = svg("g", { class: cls, "data-state": s.name });
    g.append(svg("rect", { x: p.x, y: p.y, width: W, height: H, rx: 8 }));
    g.append(svg("text", { x: p.x + W / 2, y: p.y + H / 2 },
      s.skill ? `${s.name} (${s.skill})` : s.name));
    root.append(g);
  }
  box.append(root);
  return box;
}

function render(st) {
  document.getElementById("skill-string").textContent = st.skill_string || "—";
  const status = document.getElementById("skill-status");
  status.textContent = st.status.replace(/^S_/, "");
  status.className = "status " + st.status;
  document.getElementById("skill-error").textContent = st.error;
  document.getElementById("skill-msgid").textContent = st.msgid ? "#" + st.msgid : "";
  document.getElementById("skill-controller").textContent = st.exclusive_controller || "none";
  const graphs = document.getElementById("graphs");
  const tbody = document.querySelector("#trace tbody");
  graphs.textContent = "";
  tbody.textContent = "";
  const ex = st.execution;
  if (!ex) {
    graphs.innerHTML = '<p class="hint">nothing has run yet</p>';
    return;
  }
  const rows = [];
  for (const call of ex.calls) {
    const taken = new Set(call.trace.map((t) => t.src + ">" + t.dst));
    graphs.append(drawGraph(call.skill, call.graph, call.state, taken));
    let sub = call.sub;
    while (sub) {
      graphs.append(drawGraph(sub.skill, sub.graph, sub.state, new Set()));
      sub = sub.sub;
    }
    for (const t of call.trace) rows.push([t.time, call.skill, t]);
  }
  rows.sort((a, b) => b[0] - a[0]);
  const t0 = rows.length ? Math.min(...rows.map((r) => r[0])) : 0;
  for (const [time, skill, t] of rows) {
    const tr = document.createElement("tr");
    tr.append(td("+" + (time - t0).toFixed(2) + " s"), td(skill), td(t.src), td(t.dst),
      td(t.reason));
    tbody.append(tr);
  }
}

async function poll() {
  const r = await api("GET", "/api/skiller");
  if (r.ok) {
    const text = JSON.stringify(r.data);
    if (text !== lastJson) {
      lastJson = text;
      render(r.data);
    }
  }
  setTimeout(poll, 200);
}

async function loadCatalog() {
  const r = await api("GET", "/api/skiller/skills");
  if (!r.ok) return;
  const tbody = document.querySelector("#catalog tbody");
  tbody.textContent = "";
  for (const s of r.data) {
    const params = s.parameters.map((p) =>
      p.name + (p.type ? ": " + p.type : "") + (p.required ? "" : " = " + p.default)).join(", ");
    const tr = document.createElement("tr");
    tr.dataset.skill = s.name;
    tr.append(td(s.name), td(params), td((s.doc || "").split("\n\n")[0].replace(/``/g, "")));
    tbody.append(tr);
  }
}

function showResult(r, okText) {
  const el = document.getElementById("exec-result");
  if (r.ok) {
    el.className = "result ok";
    el.textContent = okText(r.data);
  } else {
    el.className = "result error";
    let text = (r.data && r.data.error) || ("HTTP " + r.status);
    if (r.status === 401) text += " — open the web view with its token first";
    el.textContent = text;
  }
}

window.addEventListener("DOMContentLoaded", () => {
  if (!token()) {
    document.getElementById("token-hint").textContent =
      "no token: executing needs the token printed when the web view starts";
  }
  document.getElementById("exec-form").addEventListener("submit", async (ev) => {
    ev.preventDefault();
    const text = document.getElementById("exec-input").value.trim();
    const steal = document.getElementById("exec-steal").checked;
    const r = await api("POST", "/api/skiller/exec", { skill_string: text, steal: steal });
    showResult(r, (d) => "sent (message #" + d.msgid + ")");
  });
  document.getElementById("stop-button").addEventListener("click", async () => {
    showResult(await api("POST", "/api/skiller/stop", {}), () => "stop sent");
  });
  document.getElementById("release-button").addEventListener("click", async () => {
    showResult(await api("POST", "/api/skiller/release", {}), () => "release sent");
  });
  loadCatalog();
  poll();
});
