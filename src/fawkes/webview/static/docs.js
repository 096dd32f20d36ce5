/* fawkes-py web view: /docs, the REST API from /api/openapi.json, with a form per operation.
   A small renderer of the OpenAPI 3 document (no libraries): operations grouped by path,
   their parameters, request body and responses, schemas resolved from $ref, and "execute"
   to try an operation (with the token the main page stored, for changes). */
"use strict";

const DOCS_TOKEN_KEY = "fawkes-webview-token";  // shared with the main page (app.js)

function mk(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === null || v === undefined || v === false) continue;
    if (k === "class") e.className = v;
    else if (k === "text") e.textContent = v;
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of children) {
    if (c === null || c === undefined) continue;
    e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return e;
}

const Docs = {
  spec: null,

  token() {
    try { return localStorage.getItem(DOCS_TOKEN_KEY) || ""; } catch (e) { return ""; }
  },

  /* The schema a {$ref: "#/components/schemas/X"} points to (one level). */
  resolve(schema) {
    if (schema && schema.$ref && schema.$ref.startsWith("#/components/schemas/")) {
      const name = schema.$ref.slice("#/components/schemas/".length);
      return (this.spec.components.schemas || {})[name] || {};
    }
    return schema || {};
  },

  /* A short type text: "InterfaceInfo[]", "string", "object"... */
  typeText(schema) {
    if (!schema) return "";
    if (schema.$ref) return schema.$ref.split("/").pop();
    if (schema.type === "array") return this.typeText(schema.items) + "[]";
    let t = schema.type || (schema.additionalProperties ? "object" : "any");
    if (schema.enum) t += " (" + schema.enum.join(" | ") + ")";
    return t;
  },

  /* An example value built from a schema (for request body templates). */
  example(schema, depth) {
    const s = this.resolve(schema);
    if ((depth || 0) > 4) return null;
    if (s.enum) return s.enum[0];
    if (s.type === "array") return [this.example(s.items, (depth || 0) + 1)];
    if (s.type === "object" || s.properties) {
      const out = {};
      for (const [k, v] of Object.entries(s.properties || {})) out[k] = this.example(v, (depth || 0) + 1);
      return out;
    }
    return { string: "", integer: 0, number: 0, boolean: false }[s.type] ?? null;
  },

  render() {
    const info = this.spec.info || {};
    const head = document.getElementById("docs-info");
    head.textContent = "";
    head.append(mk("h1", { text: (info.title || "API") + " " + (info.version ? "v" + info.version : "") }),
      mk("p", { text: info.description || "" }),
      mk("p", { class: "hint", text: "OpenAPI " + this.spec.openapi + " · " +
        Object.keys(this.spec.paths).length + " paths · changes need the token (top right)" }));
    const box = document.getElementById("docs-ops");
    box.textContent = "";
    for (const [path, item] of Object.entries(this.spec.paths)) {
      for (const method of ["get", "put", "post", "delete", "patch", "head", "options"]) {
        if (item[method]) box.append(this.operation(path, method, item[method]));
      }
    }
    const schemas = document.getElementById("docs-schemas");
    schemas.textContent = "";
    for (const [name, s] of Object.entries((this.spec.components || {}).schemas || {})) {
      schemas.append(mk("details", { class: "op", "data-schema": name },
        mk("summary", null, mk("span", { class: "op-path", text: name }),
          mk("span", { class: "op-summary", text: s.description || s.type || "" })),
        mk("div", { class: "op-body" }, mk("pre", { class: "schema", text: JSON.stringify(s, null, 2) }))));
    }
    this.filter();
  },

  operation(path, method, op) {
    const locked = (op.security || []).length > 0;
    const body = mk("div", { class: "op-body" });
    if (op.description) body.append(mk("p", { text: op.description }));
    const params = op.parameters || [];
    const inputs = {};
    if (params.length) {
      const tbody = mk("tbody");
      for (const p of params) {
        const input = mk("input", { class: "param", type: "text", name: p.name, size: 28,
          placeholder: p.required ? "required" : "optional" });
        inputs[p.name] = { input: input, where: p.in, required: !!p.required };
        tbody.append(mk("tr", null, mk("td", { text: p.name + (p.required ? " *" : "") }),
          mk("td", { text: p.in }), mk("td", { text: this.typeText(p.schema) }),
          mk("td", { text: p.description || "" }), mk("td", null, input)));
      }
      body.append(mk("h4", { text: "Parameters" }), mk("table", { class: "list params" },
        mk("thead", null, mk("tr", null, ...["name", "in", "type", "description", "value"].map((h) => mk("th", { text: h })))),
        tbody));
    }
    let bodyInput = null;
    const rb = op.requestBody && (op.requestBody.content || {})["application/json"];
    if (rb) {
      body.append(mk("h4", { text: "Request body (JSON)" + (op.requestBody.description ? ": " + op.requestBody.description : "") }));
      bodyInput = mk("textarea", { class: "body", spellcheck: "false" });
      bodyInput.value = JSON.stringify(this.example(rb.schema), null, 2);
      body.append(bodyInput);
    }
    const rows = mk("tbody");
    for (const [code, r] of Object.entries(op.responses || {})) {
      const schema = r.content && r.content["application/json"] ? r.content["application/json"].schema : null;
      rows.append(mk("tr", null, mk("td", { text: code }), mk("td", { text: r.description || "" }),
        mk("td", { text: schema ? this.typeText(schema) : "" })));
    }
    body.append(mk("h4", { text: "Responses" }), mk("table", { class: "list responses" },
      mk("thead", null, mk("tr", null, mk("th", { text: "status" }), mk("th", { text: "meaning" }), mk("th", { text: "body" }))),
      rows));
    const status = mk("span", { class: "answer-status" });
    const answer = mk("pre", { class: "answer", hidden: true });
    const run = mk("button", { type: "button", class: "execute", text: "execute" });
    run.addEventListener("click", () => this.execute(path, method, inputs, bodyInput, status, answer));
    body.append(mk("div", { class: "toolbar" }, run, status), answer);
    return mk("details", { class: "op", "data-path": path, "data-method": method },
      mk("summary", null, mk("span", { class: "method " + method, text: method.toUpperCase() }),
        mk("span", { class: "op-path", text: path }), mk("span", { class: "op-summary", text: op.summary || "" }),
        locked ? mk("span", { class: "op-lock", text: "needs the token" }) : null),
      body);
  },

  /* The URL of an operation with its parameters filled in; throws naming a missing one. */
  url(path, inputs) {
    let url = path;
    const query = new URLSearchParams();
    for (const [name, p] of Object.entries(inputs)) {
      const value = p.input.value.trim();
      if (p.where === "path") {
        if (!value) throw new Error("parameter '" + name + "' is required");
        // ids and config paths may contain '/': each segment is encoded on its own
        const encoded = value.replace(/^\/+/, "").split("/").map(encodeURIComponent).join("/");
        url = url.replace("{" + name + "}", encoded);
      } else if (p.where === "query" && value) {
        query.set(name, value);
      }
    }
    const q = query.toString();
    return q ? url + "?" + q : url;
  },

  async execute(path, method, inputs, bodyInput, status, answer) {
    answer.hidden = false;
    let url;
    try { url = this.url(path, inputs); } catch (e) {
      status.textContent = String(e.message); answer.textContent = ""; return;
    }
    const headers = {};
    const token = this.token();
    if (token) headers["Authorization"] = "Bearer " + token;
    let body;
    if (bodyInput) {
      headers["Content-Type"] = "application/json";
      body = bodyInput.value;
    }
    status.textContent = method.toUpperCase() + " " + url + " …";
    let resp;
    try {
      resp = await fetch(url, { method: method.toUpperCase(), headers: headers, body: body });
    } catch (e) {
      status.textContent = "no connection: " + e; return;
    }
    const text = await resp.text();
    status.textContent = resp.status + " " + resp.statusText + " · " + method.toUpperCase() + " " + url;
    status.dataset.status = String(resp.status);
    try { answer.textContent = JSON.stringify(JSON.parse(text), null, 2); } catch (e) { answer.textContent = text; }
  },

  filter() {
    const f = document.getElementById("docs-filter").value.toLowerCase();
    for (const d of document.querySelectorAll("#docs-ops details.op")) {
      d.hidden = !!f && !d.textContent.toLowerCase().includes(f);
    }
  },
};

window.addEventListener("DOMContentLoaded", async () => {
  const input = document.getElementById("token-input");
  input.value = Docs.token();
  document.getElementById("token-form").addEventListener("submit", (ev) => {
    ev.preventDefault();
    try { localStorage.setItem(DOCS_TOKEN_KEY, input.value.trim()); } catch (e) { /* no storage */ }
  });
  document.getElementById("docs-filter").addEventListener("input", () => Docs.filter());
  const resp = await fetch("/api/openapi.json");
  if (!resp.ok) {
    document.getElementById("docs-info").textContent = "cannot read /api/openapi.json: HTTP " + resp.status;
    return;
  }
  Docs.spec = await resp.json();
  Docs.render();
});
