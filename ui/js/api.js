// The one client of the /v1 API. The API key lives in sessionStorage (this tab only) and
// travels only in the Authorization header; never in a URL, a log or localStorage.

const KEY = "sprung.apiKey";

/** An API error: the problem+json body's status, title, detail and field. */
export class Problem extends Error {
  constructor(status, body) {
    super(body && body.detail ? body.detail : `HTTP ${status}`);
    this.status = status;
    this.title = (body && body.title) || "";
    this.detail = (body && body.detail) || this.message;
    this.field = (body && body.field) || null;
    this.body = body;
  }
}

export function apiKey() {
  return sessionStorage.getItem(KEY);
}

export function signOut() {
  sessionStorage.removeItem(KEY);
  showWho();
}

function showWho() {
  const who = document.getElementById("who");
  const out = document.getElementById("signout");
  if (!who || !out) return;
  const signed = Boolean(apiKey());
  who.textContent = signed ? "signed in with a team key" : "";
  out.hidden = !signed;
}

let pending = null;

/** Asks for a key in the sign-in dialog; resolves once one is given. */
export function signIn(why) {
  if (pending) return pending;
  const dlg = document.getElementById("signin");
  const form = document.getElementById("signin-form");
  const input = document.getElementById("signin-key");
  const err = document.getElementById("signin-error");
  document.getElementById("signin-why").textContent =
    why || "This server has teams: give your team's API key.";
  err.textContent = apiKey() ? "That key was refused: unknown or revoked." : "";
  input.value = "";
  pending = new Promise((resolve) => {
    const done = (ev) => {
      ev.preventDefault();
      const k = input.value.trim();
      if (!k) return;
      sessionStorage.setItem(KEY, k);
      form.removeEventListener("submit", done);
      dlg.close();
      pending = null;
      showWho();
      resolve();
    };
    form.addEventListener("submit", done);
  });
  dlg.showModal();
  input.focus();
  return pending;
}

async function send(path, opts) {
  const headers = new Headers(opts.headers || {});
  const key = apiKey();
  if (key) headers.set("Authorization", "Bearer " + key);
  if (opts.json !== undefined) {
    headers.set("Content-Type", "application/json");
  }
  if (!headers.has("Accept")) headers.set("Accept", "application/json");
  return fetch(path, {
    method: opts.method || "GET",
    headers,
    body: opts.json !== undefined ? JSON.stringify(opts.json) : opts.body,
    credentials: "omit",
    cache: "no-store",
  });
}

/** Calls the API; JSON back, or a Problem thrown. A 401 asks for a key and tries again. */
export async function api(path, opts = {}) {
  for (;;) {
    const r = await send(path, opts);
    if (r.status === 401) {
      const body = await r.json().catch(() => null);
      await signIn(body && body.detail);
      continue;
    }
    if (r.status === 204) return null;
    const type = r.headers.get("content-type") || "";
    if (!r.ok) {
      const body = type.includes("json") ? await r.json().catch(() => null) : null;
      throw new Problem(r.status, body);
    }
    if (opts.text) return r.text();
    if (opts.blob) return r.blob();
    return type.includes("json") ? r.json() : r.text();
  }
}

/** A fresh Idempotency-Key for a create request. */
export function idempotencyKey() {
  const b = crypto.getRandomValues(new Uint8Array(16));
  return "ui-" + Array.from(b, (x) => x.toString(16).padStart(2, "0")).join("");
}

showWho();
