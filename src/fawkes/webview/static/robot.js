/* fawkes-py web view: the robot view (map, pose, laser, planned path; click to send a goal). */
"use strict";

const Robot = {
  map: null,
  cfg: null,
  pose: null,       // {x, y, yaw}
  laser: null,      // Laser360Interface data
  path: null,       // NavPathInterface data
  nav: null,        // NavigatorInterface data
  poseFrame: "map", // frame of the pose (the view's fixed frame)
  tfs: {},          // child frame -> {parent, x, y, yaw}: the tree from TransformInterface /tf/*
  tfUids: new Set(),
  tfListed: 0,      // when the /tf/* interfaces were last listed (ms)
  unsubs: [],
  view: null,       // world -> canvas transform
  pending: false,
  inited: false,

  async show() {
    const canvas = document.getElementById("robot-canvas");
    if (!this.inited) {
      this.inited = true;
      canvas.addEventListener("click", (ev) => this.click(ev));
      window.addEventListener("resize", () => this.schedule());
    }
    this.cfg = FW.robotConfig || {};
    if (!this.map) await this.loadMap();
    const keys = [["pose", (m) => { this.pose = poseOf(m.data); this.poseFrame = (m.data && m.data.frame) || "map"; }],
      ["laser", (m) => { this.laser = m.data; }],
      ["path", (m) => { this.path = m.data; }],
      ["navigator", (m) => { this.nav = m.data; }]];
    for (const [key, fn] of keys) {
      const uid = this.cfg[key];
      if (!uid) continue;
      this.unsubs.push(subscribe(uid, (m) => {
        if (m.type === "data") fn(m);
        else if (key === "pose") this.pose = null;
        this.schedule();
      }));
    }
    this.watchTf();
    this.schedule();
  },

  hide() {
    for (const u of this.unsubs) u();
    this.unsubs = [];
    this.tfUids = new Set();
  },

  /* Subscribe to every TransformInterface /tf/<child> (again at most every 2 s, for new ones). */
  async watchTf() {
    const now = Date.now();
    if (now - this.tfListed < 2000) return;
    this.tfListed = now;
    const r = await api("GET", "/api/blackboard/interfaces");
    if (!r.ok || !Array.isArray(r.data)) return;
    for (const i of r.data) {
      if (i.type !== "TransformInterface" || !String(i.id).startsWith("/tf/")) continue;
      const uid = i.type + "::" + i.id;
      if (this.tfUids.has(uid)) continue;
      this.tfUids.add(uid);
      this.unsubs.push(subscribe(uid, (m) => {
        if (m.type !== "data" || !m.data || !m.data.child_frame) return;
        const p = poseOf(m.data);
        if (p) this.tfs[m.data.child_frame] = { parent: m.data.frame, x: p.x, y: p.y, yaw: p.yaw };
      }));
    }
  },

  /* The 2-D pose {x, y, yaw} of `frame` in `target` through the tree, or null if not linked. */
  frameIn(frame, target) {
    let x = 0, y = 0, yaw = 0, f = frame;
    for (let n = 0; n < 50 && f !== target; n++) {
      const t = this.tfs[f];
      if (!t) return null;
      const c = Math.cos(t.yaw), s = Math.sin(t.yaw);
      [x, y, yaw] = [t.x + c * x - s * y, t.y + s * x + c * y, t.yaw + yaw];
      f = t.parent;
    }
    return f === target ? { x: x, y: y, yaw: yaw } : null;
  },

  /* Where the laser's origin is in the view's frame: through the tree if the laser frame is
     linked to the pose's frame, else (no transforms) at the robot's pose. */
  laserOrigin() {
    const frame = this.laser && this.laser.frame;
    const viaTf = frame ? this.frameIn(frame, this.poseFrame) : null;
    if (!viaTf && frame && Object.keys(this.tfs).length) this.watchTf();
    return viaTf || this.pose;
  },

  async loadMap() {
    const status = document.getElementById("robot-status");
    const r = await api("GET", this.cfg.map_url || "/api/demo/map");
    if (r.ok) {
      this.map = r.data;
      status.textContent = "map " + (r.data.name || "") + " · " + (this.cfg.pose || "");
    } else {
      status.textContent = "no map: " + errorText(r);
    }
  },

  schedule() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => { this.pending = false; this.draw(); });
  },

  bounds() {
    if (this.map && this.map.bounds) return this.map.bounds;
    if (this.pose) return [this.pose.x - 5, this.pose.y - 5, this.pose.x + 5, this.pose.y + 5];
    return [-5, -5, 5, 5];
  },

  draw() {
    const c = document.getElementById("robot-canvas");
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(100, c.clientWidth), h = Math.max(100, c.clientHeight);
    if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) {
      c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
    }
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.fillStyle = "#f7f7f2";
    g.fillRect(0, 0, w, h);
    const [x0, y0, x1, y1] = this.bounds();
    const margin = 20;
    const scale = Math.min((w - 2 * margin) / (x1 - x0), (h - 2 * margin) / (y1 - y0));
    const ox = (w - scale * (x1 - x0)) / 2, oy = (h - scale * (y1 - y0)) / 2;
    this.view = { x0: x0, y1: y1, scale: scale, ox: ox, oy: oy };
    const P = (x, y) => [ox + (x - x0) * scale, oy + (y1 - y) * scale];

    // area of interest and a 1 m grid
    g.fillStyle = "#ffffff";
    const [bx, by] = P(x0, y1);
    g.fillRect(bx, by, (x1 - x0) * scale, (y1 - y0) * scale);
    g.strokeStyle = "#ececea";
    g.lineWidth = 1;
    for (let gx = Math.ceil(x0); gx <= x1; gx++) { const [a, b] = P(gx, y0), [, d] = P(gx, y1); line(g, a, b, a, d); }
    for (let gy = Math.ceil(y0); gy <= y1; gy++) { const [a, b] = P(x0, gy), [c2] = P(x1, gy); line(g, a, b, c2, b); }

    if (this.map) {
      g.fillStyle = "#3b3b3b";
      for (const poly of this.map.polygons || []) fillPoly(g, poly, P);
      g.strokeStyle = "#c9a66b";
      g.setLineDash([4, 3]);
      for (const poly of this.map.unmapped_polygons || []) strokePoly(g, poly, P);
      g.setLineDash([]);
      g.fillStyle = "#6b7280";
      g.font = "11px sans-serif";
      for (const [name, p] of Object.entries(this.map.places || {})) {
        const [px, py] = P(p[0], p[1]);
        g.beginPath(); g.arc(px, py, 2.5, 0, 2 * Math.PI); g.fill();
        g.fillText(name, px + 4, py - 4);
      }
    }

    const pose = this.pose;
    // planned path, from the robot through the nodes
    const nodes = pathNodes(this.path, this.map);
    if (nodes.length) {
      g.strokeStyle = "#2e9e5b";
      g.lineWidth = 2.5;
      g.beginPath();
      let first = true;
      if (pose) { const [a, b] = P(pose.x, pose.y); g.moveTo(a, b); first = false; }
      for (const [nx, ny] of nodes) {
        const [a, b] = P(nx, ny);
        if (first) { g.moveTo(a, b); first = false; } else g.lineTo(a, b);
      }
      g.stroke();
      g.lineWidth = 1;
    }
    // goal
    const nav = this.nav;
    if (nav && !nav.final && (nav.dest_x !== 0 || nav.dest_y !== 0)) {
      const [a, b] = P(nav.dest_x, nav.dest_y);
      g.strokeStyle = "#f2a541"; g.lineWidth = 3;
      line(g, a - 7, b - 7, a + 7, b + 7); line(g, a - 7, b + 7, a + 7, b - 7);
      g.lineWidth = 1;
    }
    // laser end points, from the laser's frame (map <- odom <- base_link <- laser)
    const lo = this.laser ? this.laserOrigin() : null;
    if (lo && Array.isArray(this.laser.distances)) {
      const d = this.laser.distances, n = d.length, cw = !!this.laser.clockwise_angle;
      g.fillStyle = "#e4572e";
      for (let i = 0; i < n; i++) {
        const r = d[i];
        if (!r || r <= 0 || !isFinite(r)) continue;
        const a = lo.yaw + (cw ? -1 : 1) * (2 * Math.PI * i / n);
        const [px, py] = P(lo.x + r * Math.cos(a), lo.y + r * Math.sin(a));
        g.fillRect(px - 1.5, py - 1.5, 3, 3);
      }
    }
    // robot
    if (pose) {
      const [px, py] = P(pose.x, pose.y);
      const rad = Math.max(5, 0.25 * scale);
      g.fillStyle = "rgba(45, 93, 123, 0.85)";
      g.beginPath(); g.arc(px, py, rad, 0, 2 * Math.PI); g.fill();
      g.strokeStyle = "#f2c14e"; g.lineWidth = 2.5;
      line(g, px, py, px + rad * 1.4 * Math.cos(-pose.yaw), py + rad * 1.4 * Math.sin(-pose.yaw));
      g.lineWidth = 1;
      const status = document.getElementById("robot-status");
      status.textContent = (this.map ? "map " + this.map.name + " · " : "") + "pose x " + pose.x.toFixed(2) +
        " y " + pose.y.toFixed(2) + " θ " + pose.yaw.toFixed(2) +
        (nav ? " · navigator " + (nav.final ? "idle" : "driving") + (nav.error_code ? " (error " + nav.error_code + ")" : "") : "");
    }
  },

  toWorld(ev) {
    const c = document.getElementById("robot-canvas");
    const rect = c.getBoundingClientRect();
    const v = this.view;
    if (!v) return null;
    const cx = ev.clientX - rect.left, cy = ev.clientY - rect.top;
    return [v.x0 + (cx - v.ox) / v.scale, v.y1 - (cy - v.oy) / v.scale];
  },

  async click(ev) {
    const p = this.toWorld(ev);
    const uid = this.cfg.navigator;
    if (!p || !uid) return;
    const pose = this.pose;
    const ori = pose ? Math.atan2(p[1] - pose.y, p[0] - pose.x) : 0;
    const goal = document.getElementById("robot-goal");
    goal.textContent = "sending a goal…";
    const r = await api("POST", ifacePath(uid) + "/messages/CartesianGotoMessage", { x: p[0], y: p[1], orientation: ori });
    goal.className = r.ok ? "ok" : "error";
    goal.textContent = r.ok
      ? "goal (" + p[0].toFixed(2) + ", " + p[1].toFixed(2) + ") sent, message id " + r.data.msgid
      : "goal not sent: " + errorText(r);
  },
};

function line(g, a, b, c, d) { g.beginPath(); g.moveTo(a, b); g.lineTo(c, d); g.stroke(); }

function fillPoly(g, poly, P) {
  g.beginPath();
  poly.forEach((pt, i) => { const [x, y] = P(pt[0], pt[1]); if (i === 0) g.moveTo(x, y); else g.lineTo(x, y); });
  g.closePath(); g.fill();
}

function strokePoly(g, poly, P) {
  g.beginPath();
  poly.forEach((pt, i) => { const [x, y] = P(pt[0], pt[1]); if (i === 0) g.moveTo(x, y); else g.lineTo(x, y); });
  g.closePath(); g.stroke();
}

/* Pose of a Position3DInterface: translation and the yaw of the (x, y, z, w) quaternion. */
function poseOf(d) {
  if (!d || !Array.isArray(d.translation) || !Array.isArray(d.rotation)) return null;
  const [qx, qy, qz, qw] = d.rotation;
  const yaw = Math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz));
  return { x: d.translation[0], y: d.translation[1], yaw: isFinite(yaw) ? yaw : 0 };
}

/* Nodes of a NavPathInterface: "x,y" (or "x y") in the map frame, or place names of the map. */
function pathNodes(path, map) {
  if (!path) return [];
  const n = Math.min(Number(path.path_length) || 0, 40);
  const out = [];
  for (let i = 1; i <= n; i++) {
    const text = String(path["path_node_" + i] || "").trim();
    if (!text) continue;
    const nums = text.replace(/[()[\]]/g, "").split(/[\s,;]+/).filter((s) => s !== "").map(Number);
    if (nums.length >= 2 && nums.every((v) => isFinite(v))) out.push([nums[0], nums[1]]);
    else if (map && map.places && map.places[text]) out.push([map.places[text][0], map.places[text][1]]);
  }
  return out;
}

registerPage("robot", Robot);
