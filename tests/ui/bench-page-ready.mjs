// Measures how long a job page takes to be ready to use (every plot drawn) in headless
// Chromium, for a 200-sample job of paper 003's model, and the compressed size of the assets.
// Not a test: `node bench-page-ready.mjs [runs]` prints the figures for docs/BENCHMARKS.md.
import { startServer, startBrowser, newPage, example } from "./harness.mjs";

const runs = Number(process.argv[2] || 15);
const server = await startServer();
const { browser, close } = await startBrowser();
try {
  const job = await server.api("/v1/jobs", { method: "POST", json: { ...example("ev-cornering.json"), plan: { samples: 200, seed: 2025, iterations: 2000 } } });
  await server.waitDone(job.id, undefined, 600000);
  // Asset sizes as served with gzip.
  const html = await (await fetch(server.url + "/")).text();
  const base = html.match(/\/assets\/[0-9a-f]+/)[0];
  let raw = 0;
  let gz = 0;
  for (const f of ["app.css", "icon.svg", "js/main.js", "js/api.js", "js/dom.js", "js/format.js", "js/plots.js", "js/pages/jobs.js", "js/pages/models.js",
    "js/pages/new.js", "js/pages/job.js", "js/pages/external.js", "vendor/plotly-basic.min.js"]) {
    const a = await fetch(`${server.url}${base}/${f}`, { headers: { "accept-encoding": "identity" } });
    raw += (await a.arrayBuffer()).byteLength;
    const b = await fetch(`${server.url}${base}/${f}`, { headers: { "accept-encoding": "gzip" }, decompress: false });
    gz += Number(b.headers.get("content-length"));
  }
  const times = [];
  for (let i = 0; i < runs; i++) {
    const { page, context } = await newPage(browser); // a fresh context: an empty cache
    const t0 = Date.now();
    await page.goto(`${server.url}/jobs/${job.id}`);
    await page.waitForFunction(() => document.getElementById("job-page")?.dataset.ready?.startsWith("done|"), null, { timeout: 30000 });
    times.push(Date.now() - t0);
    await context.close();
  }
  times.sort((a, b) => a - b);
  const q = (p) => times[Math.min(times.length - 1, Math.floor(p * times.length))];
  console.log(JSON.stringify({ samples: 200, runs, ready_ms: { min: times[0], median: q(0.5), max: times[times.length - 1] },
    assets_bytes: raw, assets_gzip_bytes: gz }, null, 1));
} finally {
  await close();
  server.stop();
}
