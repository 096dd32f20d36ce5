/* fawkes-py web view: the blackboard, plots, plugins, log, config and statistics pages. */
"use strict";

const NUMERIC_KINDS = new Set(["int", "float", "byte", "bool", "enum"]);
const PLOTS_KEY = "fawkes-webview-plots";

/* ================================================================== blackboard */

const Blackboard = {
  interfaces: [],
  selected: null,
  unsub: null,
  stopStream: null,

  show(arg, first) {
    if (!this.stopStream) {
      this.stopStream = stream("interfaces");
      this.offList = on("interfaces", (m) => { this.interfaces = m.interfaces; this.renderList(); });
      api("GET", "/api/blackboard/interfaces").then((r) => {
        if (r.ok) { this.interfaces = r.data; this.renderList(); }
      });
      document.getElementById("bb-filter").addEventListener("input", () => this.renderList());
    }
    if (arg && arg !== this.selected) this.select(arg);
  },

  hide() {
    if (this.unsub) { this.unsub(); this.unsub = null; }
    this.selected = null;
    if (this.stopStream) { this.stopStream(); this.stopStream = null; this.offList(); }
  },

  renderList() {
    const body = document.querySelector("#bb-list tbody");
    const filter = document.getElementById("bb-filter").value.toLowerCase();
    body.textContent = "";
    for (const i of this.interfaces) {
      if (i.uid === this.selected) {  // the detail header follows the list
        const n = document.getElementById("bb-num-readers");
        if (n) n.textContent = String(i.num_readers);
      }
      if (filter && !i.uid.toLowerCase().includes(filter)) continue;
      const tr = el("tr", { class: "clickable" + (i.uid === this.selected ? " selected" : ""), "data-uid": i.uid },
        el("td", { text: i.uid }),
        el("td", { text: i.writer || (i.has_writer ? "?" : "—") }),
        el("td", { text: String(i.num_readers) }));
      tr.addEventListener("click", () => { location.hash = "#/blackboard/" + encodeURIComponent(i.uid); });
      body.append(tr);
    }
  },

  async select(uid) {
    if (this.unsub) { this.unsub(); this.unsub = null; }
    this.selected = uid;
    this.renderList();
    const box = document.getElementById("bb-detail");
    box.textContent = "";
    box.append(el("h2", { text: uid }), el("p", { class: "hint", text: "loading…" }));
    const r = await api("GET", ifacePath(uid));
    if (this.selected !== uid) return;
    box.textContent = "";
    if (!r.ok) {
      box.append(el("h2", { text: uid }), el("p", { class: "error", text: errorText(r) }));
      return;
    }
    this.render(box, uid, r.data);
    this.unsub = subscribe(uid, (m) => this.update(box, m));
  },

  render(box, uid, d) {
    box.append(el("h2", { text: uid }));
    const readers = d.readers || [];
    box.append(el("div", { class: "meta" },
      "writer: ", el("span", { id: "bb-writer", text: d.writer || "none" }),
      " · readers: ", el("span", { id: "bb-num-readers", text: String(d.num_readers ?? readers.length) }),
      (readers.length ? " (" + readers.join(", ") + ")" : "") +
      " · hash " + (d.hash || "") + " · updated ",
      el("span", { id: "bb-timestamp", text: clockTime(d.timestamp) })));
    this.polar = null;
    const ranges = d.fields.find((f) => f.name === "distances" && f.array && f.kind === "float");
    if (ranges) {  // a laser: its ranges as a polar chart (live)
      const canvas = el("canvas", { id: "bb-polar", class: "polar", title: "ranges (m) around the sensor" });
      box.append(el("div", { class: "polar-wrap" }, canvas));
      this.polar = new PolarChart(canvas);
      this.polar.set(d.data.distances, d.data.clockwise_angle);
    }
    const table = el("table", { class: "list", id: "bb-fields" },
      el("thead", null, el("tr", null, el("th", { text: "field" }), el("th", { text: "type" }),
        el("th", { text: "value" }), el("th"))));
    const tbody = el("tbody");
    for (const f of d.fields) {
      const plotBtn = NUMERIC_KINDS.has(f.kind) && f.kind !== "enum"
        ? el("button", { class: "small", type: "button", title: "plot this field", text: "plot",
            onclick: () => Plots.add(uid, f.name, 0, true) })
        : null;
      tbody.append(el("tr", { title: f.comment },
        el("td", { text: f.name }),
        el("td", { text: f.type + (f.array ? "[" + f.length + "]" : "") }),
        el("td", { class: "value", "data-field": f.name, text: showValue(d.data[f.name]) }),
        el("td", null, plotBtn)));
    }
    table.append(tbody);
    box.append(table);
    if (d.messages && d.messages.length) {
      box.append(el("h3", { text: "Messages" }));
      for (const m of d.messages) box.append(this.messageForm(uid, m));
    }
  },

  update(box, m) {
    if (m.type === "missing") {
      const w = document.getElementById("bb-writer");
      if (w) w.textContent = "none (interface closed)";
      return;
    }
    for (const [name, v] of Object.entries(m.data)) {
      const cell = box.querySelector('td.value[data-field="' + CSS.escape(name) + '"]');
      if (cell) {
        const text = showValue(v);
        if (cell.textContent !== text) cell.textContent = text;
      }
    }
    const ts = document.getElementById("bb-timestamp");
    if (ts) ts.textContent = clockTime(m.timestamp);
    if (this.polar && m.data.distances) this.polar.set(m.data.distances, m.data.clockwise_angle);
  },

  messageForm(uid, m) {
    const fields = el("div", { class: "fields" });
    for (const f of m.fields) fields.append(el("label", { title: f.comment }, f.name + " (" + f.type + ")", fieldInput(f)));
    const result = el("span", { class: "result" });
    const form = el("form", { class: "msgform", "data-message": m.name },
      el("strong", { text: m.name }), fields,
      el("button", { type: "submit", text: "send" }), result);
    form.addEventListener("submit", async (ev) => {
      ev.preventDefault();
      const values = {};
      for (const f of m.fields) values[f.name] = readInput(form.querySelector('[name="' + CSS.escape(f.name) + '"]'), f);
      result.className = "result";
      result.textContent = "sending…";
      const r = await api("POST", ifacePath(uid) + "/messages/" + encodeURIComponent(m.name), values);
      result.className = "result " + (r.ok ? "ok" : "error");
      result.textContent = r.ok ? "sent, message id " + r.data.msgid : errorText(r);
    });
    return form;
  },
};

function fieldInput(f) {
  if (f.kind === "bool" && !f.array) return el("input", { type: "checkbox", name: f.name });
  if (f.kind === "enum" && !f.array) {
    const s = el("select", { name: f.name });
    for (const item of f.enum) s.append(el("option", { value: item, text: item }));
    return s;
  }
  if (f.array) return el("input", { type: "text", name: f.name, placeholder: f.length + " values, comma-separated", size: 24 });
  if (f.kind === "string") return el("input", { type: "text", name: f.name, size: 16 });
  return el("input", { type: "text", inputmode: "decimal", name: f.name, value: "0", size: 8 });
}

function parseScalar(text, kind) {
  const t = String(text).trim();
  if (kind === "string") return text;
  if (kind === "bool") return t === "true" || t === "1";
  if (kind === "enum") return /^-?\d+$/.test(t) ? Number(t) : t;
  if (t === "") return 0;
  const n = Number(t);
  if (Number.isNaN(n)) return t;  // the server names the field in its error
  if ((kind === "int" || kind === "byte") && !Number.isInteger(n)) return t;
  return n;
}

function readInput(input, f) {
  if (!input) return null;
  if (input.type === "checkbox") return input.checked;
  if (f.array) {
    const text = input.value.trim();
    if (text === "") return new Array(f.length).fill(f.kind === "bool" ? false : 0);
    return text.split(",").map((p) => parseScalar(p, f.kind));
  }
  return parseScalar(input.value, f.kind);
}

registerPage("blackboard", Blackboard);

/* ================================================================== plots */

const Plots = {
  list: [],
  live: [],
  inited: false,

  load() {
    try { this.list = JSON.parse(localStorage.getItem(PLOTS_KEY) || "[]"); } catch (e) { this.list = []; }
    if (!Array.isArray(this.list)) this.list = [];
  },
  save() {
    try { localStorage.setItem(PLOTS_KEY, JSON.stringify(this.list)); } catch (e) { /* ignore */ }
  },

  add(uid, field, index, go) {
    this.load();
    if (!this.list.some((p) => p.uid === uid && p.field === field && p.index === index)) {
      this.list.push({ uid: uid, field: field, index: index });
      this.save();
    }
    if (go) location.hash = "#/plots";
    else if (FW.current === this) this.build();
  },

  show() {
    if (!this.inited) {
      this.inited = true;
      const uidSel = document.getElementById("plot-uid");
      uidSel.addEventListener("change", () => this.fillFields());
      document.getElementById("plot-form").addEventListener("submit", (ev) => {
        ev.preventDefault();
        const uid = uidSel.value, field = document.getElementById("plot-field").value;
        const index = Math.max(0, parseInt(document.getElementById("plot-index").value, 10) || 0);
        if (uid && field) this.add(uid, field, index, false);
      });
    }
    this.fillUids();
    this.build();
  },

  hide() {
    for (const p of this.live) p.unsub();
    this.live = [];
  },

  async fillUids() {
    const r = await api("GET", "/api/blackboard/interfaces");
    if (!r.ok) return;
    const sel = document.getElementById("plot-uid");
    const keep = sel.value;
    sel.textContent = "";
    for (const i of r.data) sel.append(el("option", { value: i.uid, text: i.uid }));
    if (keep) sel.value = keep;
    this.fillFields();
  },

  async fillFields() {
    const uid = document.getElementById("plot-uid").value;
    const sel = document.getElementById("plot-field");
    sel.textContent = "";
    if (!uid) return;
    const r = await api("GET", ifacePath(uid));
    if (!r.ok) return;
    for (const f of r.data.fields) {
      if (NUMERIC_KINDS.has(f.kind) && f.kind !== "enum") {
        sel.append(el("option", { value: f.name, text: f.name + (f.array ? "[" + f.length + "]" : "") }));
      }
    }
  },

  build() {
    this.hide();
    this.load();
    const box = document.getElementById("plots");
    box.textContent = "";
    if (!this.list.length) {
      box.append(el("p", { class: "hint", text: "No plots yet: choose a numeric field above, or use 'plot' on the blackboard page." }));
    }
    this.list.forEach((p, k) => {
      const name = p.uid + " · " + p.field + (p.index ? "[" + p.index + "]" : "");
      const canvas = el("canvas", { class: "chart" });
      const remove = el("button", { class: "small", type: "button", text: "remove",
        onclick: () => { this.list.splice(k, 1); this.save(); this.build(); } });
      box.append(el("div", { class: "plot" }, el("div", { class: "plot-head" }, el("span", { text: name }), remove), canvas));
      const chart = new LineChart(canvas, { window: 60 });
      chart.draw();
      const unsub = subscribe(p.uid, (m) => {
        if (m.type !== "data") return;
        let v = m.data[p.field];
        if (Array.isArray(v)) v = v[p.index];
        if (typeof v === "boolean") v = v ? 1 : 0;
        chart.push(p.field, Date.now() / 1000, v);
      });
      this.live.push({ unsub: unsub });
    });
  },
};

registerPage("plots", Plots);

/* ================================================================== plugins */

const Plugins = {
  stop: null,
  show() {
    if (!this.stop) {
      this.stop = stream("plugins");
      this.off = on("plugins", (m) => this.render(m.plugins));
    }
    this.refresh();
  },
  hide() {
    if (this.stop) { this.stop(); this.stop = null; this.off(); }
  },
  async refresh() {
    const r = await api("GET", "/api/plugins");
    if (r.ok) this.render(r.data);
  },
  render(plugins) {
    const body = document.querySelector("#plugin-table tbody");
    body.textContent = "";
    for (const p of plugins) {
      const actions = el("td");
      const mk = (label, fn) => el("button", { class: "small", type: "button", "data-action": label,
        disabled: p.protected, title: p.protected ? "the web view runs in this plugin" : null,
        text: label, onclick: fn });
      if (p.loaded) {
        actions.append(mk("unload", () => this.op(p.name, "unload")), " ", mk("reload", () => this.op(p.name, "reload")));
      } else if (p.state === "partial") {  // a meta plugin with some members loaded
        actions.append(mk("load", () => this.op(p.name, "load")), " ", mk("unload", () => this.op(p.name, "unload")));
      } else {
        actions.append(mk("load", () => this.op(p.name, "load")));
      }
      const missing = (p.members || []).filter((m) => !m.loaded).map((m) => m.name);
      body.append(el("tr", { "data-plugin": p.name },
        el("td", { text: p.name + (p.meta ? " (meta)" : "") }),
        el("td", { class: (p.loaded ? "ok " : (p.state === "partial" ? "warn " : "")) + "state", text: p.state }),
        el("td", { text: p.description + (p.state === "partial" ? " — not loaded: " + missing.join(", ") : "") },
          p.isolated ? el("span", { class: "isolated", title: "runs in a worker process of its own",
            text: " [isolated, pid " + p.isolated.pid + "]" }) : ""),
        actions,
        el("td", { class: "error failure", text: p.last_failure || "" })));
    }
  },
  async op(name, what) {
    const status = document.getElementById("plugin-status");
    status.className = "status";
    status.textContent = what + "ing " + name + "…";
    const path = "/api/plugins/" + encodeURIComponent(name);
    const r = what === "reload"
      ? await api("POST", path + "/reload")
      : await api("PUT", path, { desired_state: what === "load" ? "loaded" : "unloaded" });
    status.textContent = "";
    if (r.ok) {
      status.className = "status ok";
      status.textContent = name + ": " + r.data.state;
    } else {
      status.className = "status error";
      status.append(el("div", { text: "cannot " + what + " " + name + ":" }), el("pre", { class: "error", text: errorText(r) }));
    }
    this.refresh();
  },
};

registerPage("plugins", Plugins);

/* ================================================================== log */

const Log = {
  inited: false,
  off: null,
  rows: 0,
  show() {
    if (!this.inited) {
      this.inited = true;
      document.getElementById("log-level").addEventListener("change", () => this.restart());
      document.getElementById("log-filter").addEventListener("input", () => this.applyFilter());
      document.getElementById("log-clear").addEventListener("click", () => {
        document.querySelector("#log-table tbody").textContent = "";
        this.rows = 0;
      });
    }
    if (!this.off) {
      this.off = on("log", (m) => {
        const body = document.querySelector("#log-table tbody");
        if (m.backlog) {  // the cached records, newest first
          body.textContent = "";
          this.rows = 0;
          for (const r of m.records) this.addRow(r, false);
        } else {          // live records, oldest first
          for (const r of m.records) this.addRow(r, true);
        }
      });
    }
    this.restart();
  },
  hide() {
    logStream(null);
    if (this.off) { this.off(); this.off = null; }
  },
  restart() {
    logStream(document.getElementById("log-level").value, 300);
  },
  addRow(rec, newest) {
    const body = document.querySelector("#log-table tbody");
    const time = clockTime(rec.time);
    const msg = rec.exception ? rec.message + "\n" + rec.exception : rec.message;
    const tr = el("tr", { class: "lvl-" + rec.level },
      el("td", { class: "time", text: time }), el("td", { text: rec.level }),
      el("td", { text: rec.component }), el("td", { class: "message", text: msg }));
    this.filterRow(tr);
    if (newest) body.prepend(tr); else body.append(tr);
    this.rows++;
    while (this.rows > 1000 && body.lastChild) { body.lastChild.remove(); this.rows--; }
  },
  filterRow(tr) {
    const f = document.getElementById("log-filter").value.toLowerCase();
    tr.hidden = !!f && !tr.textContent.toLowerCase().includes(f);
  },
  applyFilter() {
    for (const tr of document.querySelectorAll("#log-table tbody tr")) this.filterRow(tr);
  },
};

registerPage("log", Log);

/* ================================================================== config */

const Config = {
  inited: false,
  show() {
    if (!this.inited) {
      this.inited = true;
      document.getElementById("config-reload").addEventListener("click", () => this.refresh());
      document.getElementById("config-prefix").addEventListener("change", () => this.refresh());
      document.getElementById("config-changed").addEventListener("change", () => this.refresh());
    }
    this.refresh();
  },
  seq: 0,
  async refresh() {
    const prefix = document.getElementById("config-prefix").value.trim();
    const seq = ++this.seq;
    const r = await api("GET", "/api/config" + (prefix ? "?prefix=" + encodeURIComponent(prefix) : ""));
    if (seq !== this.seq) return;  // a newer refresh was asked for meanwhile
    const status = document.getElementById("config-status");
    if (!r.ok) { status.className = "status error"; status.textContent = errorText(r); return; }
    const body = document.querySelector("#config-table tbody");
    body.textContent = "";
    const onlyChanged = document.getElementById("config-changed").checked;
    for (const e of r.data) if (!onlyChanged || e.changed) body.append(this.row(e));
  },
  text(e) {
    if (typeof e.value === "string") return e.value;
    return JSON.stringify(e.value);
  },
  row(e) {
    const value = el("td", { class: "value", text: this.text(e) });
    const actions = el("td");
    const type = el("td", { text: e.type + (e.is_default ? " (default)" : "") });
    if (e.changed) {
      const dflt = e.default === null || e.default === undefined ? "no default" : "default: " + this.text({ value: e.default });
      type.append(" ", el("span", { class: "cfg-changed-mark", text: "changed", title: dflt }));
    }
    const tr = el("tr", { "data-path": e.path, class: e.changed ? "cfg-changed" : "" },
      el("td", { text: e.path }), type, value, actions);
    const edit = el("button", { class: "small", type: "button", text: "edit", onclick: () => this.edit(tr, e, value, actions) });
    actions.append(edit);
    if (!e.is_default) {
      actions.append(" ", el("button", { class: "small", type: "button", text: "reset", title: "erase the host value",
        onclick: () => this.erase(e.path) }));
    }
    return tr;
  },
  edit(tr, e, value, actions) {
    value.textContent = "";
    const input = el("input", { class: "cfg-edit", type: "text", value: this.text(e) });
    value.append(input);
    actions.textContent = "";
    const save = el("button", { class: "small", type: "button", text: "save" });
    const cancel = el("button", { class: "small", type: "button", text: "cancel", onclick: () => this.refresh() });
    const err = el("div", { class: "error" });
    value.append(err);
    const doSave = async () => {
      const r = await api("PUT", "/api/config" + e.path.split("/").map(encodeURIComponent).join("/"), { text: input.value });
      if (r.ok) {
        const status = document.getElementById("config-status");
        status.className = "status ok";
        status.textContent = "set " + e.path + " = " + this.text(r.data);
        this.refresh();
      } else {
        err.textContent = errorText(r);
      }
    };
    save.addEventListener("click", doSave);
    input.addEventListener("keydown", (ev) => { if (ev.key === "Enter") doSave(); });
    actions.append(save, " ", cancel);
    input.focus();
  },
  async erase(path) {
    const r = await api("DELETE", "/api/config" + path.split("/").map(encodeURIComponent).join("/"));
    const status = document.getElementById("config-status");
    status.className = "status " + (r.ok ? "ok" : "error");
    status.textContent = r.ok ? "reset " + path : errorText(r);
    this.refresh();
  },
};

registerPage("config", Config);

/* ================================================================== statistics */

const Stats = {
  stop: null,
  charts: null,
  show() {
    if (!this.charts) {
      this.charts = {
        loop: new LineChart(document.getElementById("chart-loop"), { window: 60 }),
        hooks: new LineChart(document.getElementById("chart-hooks"), { window: 60 }),
      };
      this.charts.loop.draw();
      this.charts.hooks.draw();
    }
    if (!this.stop) {
      this.stop = stream("stats");
      this.off = on("stats", (m) => this.update(m));
    }
  },
  hide() {
    if (this.stop) { this.stop(); this.stop = null; this.off(); }
  },
  update(m) {
    const s = m.stats, ml = s.mainloop, t = Date.now() / 1000;
    const ms = (v) => (v * 1000);
    const cards = document.getElementById("stats-cards");
    cards.textContent = "";
    const card = (k, v) => cards.append(el("div", { class: "card" }, el("div", { class: "k", text: k }), el("div", { class: "v", text: v })));
    card("iterations", String(ml.iterations));
    card("executor", ml.executor);
    card("period (ms)", formatNumber(ms(ml.last_period)));
    card("desired (ms)", formatNumber(ms(ml.desired_period)));
    card("work (ms)", formatNumber(ms(ml.last_loop_time)));
    card("jitter p99 (ms)", formatNumber(ms(ml.jitter_p99)));
    card("overruns", String(ml.loop_time_overruns));
    if (s.blackboard) card("interfaces", String(s.blackboard.interfaces));
    card("plugins", String(s.plugins.loaded.length));
    this.charts.loop.push("period", t, ms(ml.last_period));
    this.charts.loop.push("work", t, ms(ml.last_loop_time));
    for (const h of ml.hooks) if (h.threads > 0) this.charts.hooks.push(h.hook, t, ms(h.last_time));
    this.table("stats-hooks", ["hook", "threads", "runs", "last ms", "mean ms", "max ms", "overruns"],
      ml.hooks.map((h) => [h.hook, h.threads, h.runs, formatNumber(ms(h.last_time)), formatNumber(ms(h.mean_time)), formatNumber(ms(h.max_time)), h.overruns]));
    this.table("stats-threads", ["thread", "hook", "loops", "last ms", "mean ms", "max ms", "overruns", "exceptions"],
      ml.threads.map((x) => [x.name, x.hook, x.loops, formatNumber(ms(x.last_time)), formatNumber(ms(x.mean_time)), formatNumber(ms(x.max_time)), x.overruns, x.exceptions]));
    this.table("stats-workers", ["worker of plugin", "pid", "CPU s", "RSS MB", "threads"],
      (s.workers || []).map((w) => [w.plugin, w.pid, w.cpu_time == null ? "" : formatNumber(w.cpu_time),
        w.rss_bytes == null ? "" : formatNumber(w.rss_bytes / 1e6), w.threads.length]));
  },
  table(id, heads, rows) {
    const table = document.getElementById(id);
    const head = table.querySelector("thead"), body = table.querySelector("tbody");
    if (!head.firstChild) head.append(el("tr", null, ...heads.map((h) => el("th", { text: h }))));
    body.textContent = "";
    for (const r of rows) body.append(el("tr", null, ...r.map((v) => el("td", { text: String(v) }))));
  },
};

registerPage("stats", Stats);
