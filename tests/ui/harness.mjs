// The browser tests' harness: the real sprung binary on a free loopback port with a fresh
// database, and Debian's headless Chromium driven by playwright-core. Every page fails its
// test on a console error, an uncaught exception or a Content-Security-Policy violation.
import { spawn, execFileSync } from "node:child_process";
import { mkdtempSync, mkdirSync, rmSync, readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const here = dirname(fileURLToPath(import.meta.url));
export const ROOT = join(here, "..", "..");
export const BIN = process.env.SPRUNG_BIN || join(ROOT, "target", "debug", "sprung");
export const SHOTS = join(ROOT, "target", "ui-screenshots");
mkdirSync(SHOTS, { recursive: true });

/** Reads an example job of the repository. */
export function example(name) {
  return JSON.parse(readFileSync(join(ROOT, "examples", name), "utf8"));
}

/** Starts `sprung serve` on a fresh database; `teams` are created first (name → key). */
export async function startServer({ teams = [] } = {}) {
  const dir = mkdtempSync(join(tmpdir(), "sprung-ui-"));
  const db = join(dir, "sprung.db");
  const keys = {};
  for (const t of teams) {
    keys[t] = execFileSync(BIN, ["team", "--db", db, "add", t], { encoding: "utf8" }).trim().split(/\s+/).pop();
  }
  const proc = spawn(BIN, ["serve", "--addr", "127.0.0.1:0", "--db", db, "--workers", "2"], {
    env: { ...process.env, RUST_LOG: "info", NO_COLOR: "1" },
    stdio: ["ignore", "pipe", "pipe"],
  });
  let log = "";
  const url = await new Promise((resolve, reject) => {
    const t = setTimeout(() => reject(new Error("server did not start:\n" + log)), 30000);
    const onData = (d) => {
      log += d.toString();
      // tracing writes `addr=127.0.0.1:PORT` on the "sprung listening" line.
      const m = log.match(/sprung listening[^\n]*addr=(127\.0\.0\.1:\d+)/) || log.match(/addr=(127\.0\.0\.1:\d+)[^\n]*sprung listening/);
      if (m) { clearTimeout(t); resolve(`http://${m[1]}`); }
    };
    proc.stdout.on("data", onData);
    proc.stderr.on("data", onData);
    proc.on("exit", (c) => reject(new Error(`server exited ${c}:\n${log}`)));
  });
  return {
    url, keys, db,
    log: () => log,
    async api(path, { method = "GET", json, body, headers = {}, key } = {}) {
      const h = { ...headers };
      if (json !== undefined) h["content-type"] = "application/json";
      if (key) h.authorization = `Bearer ${key}`;
      const r = await fetch(url + path, { method, headers: h, body: json !== undefined ? JSON.stringify(json) : body });
      const type = r.headers.get("content-type") || "";
      const out = type.includes("json") ? await r.json() : await r.text();
      if (!r.ok) throw Object.assign(new Error(`${method} ${path}: ${r.status} ${JSON.stringify(out)}`), { status: r.status, body: out });
      return out;
    },
    async waitDone(id, key, timeoutMs = 120000) {
      const t0 = Date.now();
      for (;;) {
        const j = await this.api(`/v1/jobs/${id}`, { key });
        if (["done", "failed", "cancelled"].includes(j.status)) return j;
        if (Date.now() - t0 > timeoutMs) throw new Error(`job ${id} still ${j.status}`);
        await new Promise((r) => setTimeout(r, 200));
      }
    },
    stop() {
      proc.kill("SIGTERM");
      rmSync(dir, { recursive: true, force: true });
    },
  };
}

/** Launches headless Chromium with the flags this closed network needs (playwright gives
 * every launch a fresh, empty profile directory of its own). */
export async function startBrowser() {
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    headless: true,
    args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
      "--disable-component-update", "--disable-sync"],
  });
  return { browser, close: () => browser.close() };
}

/** A fresh page at 1280 × 720 (the smallest size the interface supports) whose console
 * errors, page errors and CSP violations are collected in `problems`. */
export async function newPage(browser, opts = {}) {
  const context = await browser.newContext({ viewport: { width: 1280, height: 720 }, acceptDownloads: true, ...opts });
  const page = await context.newPage();
  const problems = [];
  page.on("console", (m) => { if (m.type() === "error") problems.push(`console: ${m.text()}`); });
  page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
  page.on("dialog", (d) => { problems.push(`dialog: ${d.message()}`); d.dismiss(); });
  await page.addInitScript(() => {
    document.addEventListener("securitypolicyviolation", (e) => console.error(`CSP violation: ${e.violatedDirective} ${e.blockedURI}`));
  });
  return { page, context, problems };
}

/** Saves a screenshot under target/ui-screenshots/. */
export async function shot(page, name, fullPage = false) {
  await page.screenshot({ path: join(SHOTS, `${name}.png`), fullPage });
}

/** Waits until the job page has drawn the job in `status` (its data-ready key names it). */
export async function waitJobPage(page, status, timeout = 120000) {
  await page.waitForFunction((s) => {
    const el = document.getElementById("job-page");
    return el && el.dataset.ready && el.dataset.ready.startsWith(s + "|");
  }, status, { timeout });
}

/** Formats like the page's `num` (four significant digits). */
export function num(v, digits = 4) {
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e6 || a < 1e-3) return v.toExponential(digits - 1);
  return Number(v.toPrecision(digits)).toLocaleString("en-US", { maximumFractionDigits: 12 });
}
