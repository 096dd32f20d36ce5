/* fawkes-py web view: REST calls, the live WebSocket, the token, and page routing. */
"use strict";

const TOKEN_KEY = "fawkes-webview-token";

const FW = {
  token: "",
  ws: null,
  wsOpen: false,
  handlers: new Map(),   // message type -> Set of functions
  subs: new Map(),       // uid -> Set of functions
  streams: { log: null, logBacklog: 0, stats: 0, interfaces: 0, plugins: 0 },
  pages: {},
  current: null,
  retry: 500,
};

/* ------------------------------------------------------------------ helpers */

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  if (attrs) {
    for (const [k, v] of Object.entries(attrs)) {
      if (v === null || v === undefined || v === false) continue;
      if (k === "class") e.className = v;
      else if (k === "text") e.textContent = v;
      else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
      else e.setAttribute(k, v === true ? "" : String(v));
    }
  }
  for (const c of children) {
    if (c === null || c === undefined) continue;
    e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return e;
}

function splitUid(uid) {
  const i = uid.indexOf("::");
  return [uid.slice(0, i), uid.slice(i + 2)];
}

function ifacePath(uid) {
  const [type, id] = splitUid(uid);
  return "/api/blackboard/interfaces/" + encodeURIComponent(type) + "/" +
    id.split("/").map(encodeURIComponent).join("/");
}

function showValue(v) {
  if (v === null || v === undefined) return "—";
  if (typeof v === "number") return Number.isInteger(v) ? String(v) : formatNumber(v);
  if (Array.isArray(v)) return "[" + v.map(showValue).join(", ") + "]";
  if (typeof v === "boolean") return v ? "true" : "false";
  return String(v);
}

/* A time (seconds since the epoch) as local 24-hour clock time with milliseconds,
   e.g. 18:37:03.552 (the same in every browser locale). */
function clockTime(seconds) {
  const t = new Date(seconds * 1000);
  const two = (n) => String(n).padStart(2, "0");
  return two(t.getHours()) + ":" + two(t.getMinutes()) + ":" + two(t.getSeconds()) + "." +
    String(t.getMilliseconds()).padStart(3, "0");
}

/* ------------------------------------------------------------------ REST */

async function api(method, path, body) {
  const headers = {};
  if (body !== undefined) headers["Content-Type"] = "application/json";
  if (FW.token) headers["Authorization"] = "Bearer " + FW.token;
  let resp;
  try {
    resp = await fetch(path, {
      method: method, headers: headers,
      body: body === undefined ? undefined : JSON.stringify(body),
    });
  } catch (e) {
    return { ok: false, status: 0, data: { error: "no connection: " + e } };
  }
  let data = null;
  try { data = await resp.json(); } catch (e) { data = { error: "not JSON (HTTP " + resp.status + ")" }; }
  return { ok: resp.ok, status: resp.status, data: data };
}

function errorText(r) {
  let text = (r.data && r.data.error) || ("HTTP " + r.status);
  if (r.status === 401) text += " — enter the token printed at start-up (top right)";
  return text;
}

/* ------------------------------------------------------------------ WebSocket */

function wsSend(obj) {
  if (FW.ws && FW.wsOpen) FW.ws.send(JSON.stringify(obj));
}

function wsConnect() {
  const proto = location.protocol === "https:" ? "wss://" : "ws://";
  const ws = new WebSocket(proto + location.host + "/api/ws");
  FW.ws = ws;
  ws.addEventListener("open", () => {
    FW.wsOpen = true;
    FW.retry = 500;
    document.getElementById("ws-state").className = "dot on";
    const uids = [...FW.subs.keys()];
    if (uids.length) wsSend({ op: "subscribe", uids: uids });
    if (FW.streams.log) wsSend({ op: "log", level: FW.streams.log, backlog: FW.streams.logBacklog });
    for (const op of ["stats", "interfaces", "plugins"]) {
      if (FW.streams[op] > 0) wsSend({ op: op, enable: true });
    }
  });
  ws.addEventListener("message", (ev) => {
    let msg;
    try { msg = JSON.parse(ev.data); } catch (e) { return; }
    if ((msg.type === "data" || msg.type === "missing") && FW.subs.has(msg.uid)) {
      for (const fn of FW.subs.get(msg.uid)) {
        try { fn(msg); } catch (e) { console.error(e); }
      }
    }
    const hs = FW.handlers.get(msg.type);
    if (hs) for (const fn of hs) { try { fn(msg); } catch (e) { console.error(e); } }
  });
  ws.addEventListener("close", () => {
    FW.wsOpen = false;
    document.getElementById("ws-state").className = "dot off";
    setTimeout(wsConnect, FW.retry);
    FW.retry = Math.min(FW.retry * 2, 5000);
  });
}

function on(type, fn) {
  if (!FW.handlers.has(type)) FW.handlers.set(type, new Set());
  FW.handlers.get(type).add(fn);
  return () => FW.handlers.get(type).delete(fn);
}

/* Subscribe fn to data of uid; returns a function that unsubscribes. */
function subscribe(uid, fn) {
  let set = FW.subs.get(uid);
  if (!set) {
    set = new Set();
    FW.subs.set(uid, set);
    wsSend({ op: "subscribe", uids: [uid] });
  }
  set.add(fn);
  return () => {
    set.delete(fn);
    if (set.size === 0) {
      FW.subs.delete(uid);
      wsSend({ op: "unsubscribe", uids: [uid] });
    }
  };
}

/* Turn a stream (stats, interfaces, plugins) on while something needs it. */
function stream(op) {
  FW.streams[op]++;
  if (FW.streams[op] === 1) wsSend({ op: op, enable: true });
  return () => {
    FW.streams[op]--;
    if (FW.streams[op] === 0) wsSend({ op: op, enable: false });
  };
}

/* Stream log records of at least `level` (null: stop), starting with `backlog` cached ones. */
function logStream(level, backlog) {
  FW.streams.log = level;
  FW.streams.logBacklog = backlog || 0;
  wsSend({ op: "log", level: level, backlog: backlog || 0 });
}

/* ------------------------------------------------------------------ token */

function setToken(token) {
  FW.token = token || "";
  try {
    if (FW.token) localStorage.setItem(TOKEN_KEY, FW.token);
    else localStorage.removeItem(TOKEN_KEY);
  } catch (e) { /* storage may be unavailable */ }
  document.getElementById("token-input").value = FW.token;
}

function initToken() {
  let token = "";
  try { token = localStorage.getItem(TOKEN_KEY) || ""; } catch (e) { token = ""; }
  const m = location.hash.match(/token=([^&]+)/);
  if (m) {
    token = decodeURIComponent(m[1]);
    history.replaceState(null, "", location.pathname + "#/robot");
  }
  setToken(token);
  document.getElementById("token-form").addEventListener("submit", (ev) => {
    ev.preventDefault();
    setToken(document.getElementById("token-input").value.trim());
  });
}

/* ------------------------------------------------------------------ routing */

function route() {
  const hash = location.hash.replace(/^#\/?/, "");
  const slash = hash.indexOf("/");
  let name = slash < 0 ? hash : hash.slice(0, slash);
  const arg = slash < 0 ? "" : decodeURIComponent(hash.slice(slash + 1));
  if (!FW.pages[name]) name = "robot";
  const page = FW.pages[name];
  if (FW.current && FW.current !== page && FW.current.hide) FW.current.hide();
  for (const s of document.querySelectorAll(".page")) s.classList.remove("active");
  document.getElementById("page-" + (page.section || name)).classList.add("active");
  for (const a of document.querySelectorAll("#nav a")) {
    a.classList.toggle("active", a.dataset.page === name);
  }
  const first = FW.current !== page;
  FW.current = page;
  page.show(arg, first);
}

function registerPage(name, page) {
  FW.pages[name] = page;
}

async function loadExtensions() {
  const r = await api("GET", "/api/webview");
  if (!r.ok) return;
  const nav = document.getElementById("ext-nav");
  nav.textContent = "";
  (r.data.pages || []).forEach((p, i) => {
    nav.append(el("a", { href: "#/ext/" + i, "data-page": "ext", title: "added by " + p.owner, text: p.title }));
  });
  FW.extPages = r.data.pages || [];
  FW.robotConfig = r.data.robot || {};
}

registerPage("ext", {
  section: "ext",
  show(arg) {
    const p = (FW.extPages || [])[Number(arg)];
    const frame = document.getElementById("ext-frame");
    if (p && frame.getAttribute("src") !== p.url) frame.setAttribute("src", p.url);
  },
});

window.addEventListener("DOMContentLoaded", async () => {
  initToken();
  wsConnect();
  await loadExtensions();
  window.addEventListener("hashchange", route);
  route();
});
