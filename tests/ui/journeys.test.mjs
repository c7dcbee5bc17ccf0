// Users' journeys through the browser interface, in real headless Chromium against the real
// server. Each test checks what the page shows against what the API answers (the
// independent expectation) and saves screenshots under target/ui-screenshots/.
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { startServer, startBrowser, newPage, shot, waitJobPage, example, num } from "./harness.mjs";

let server;
let chrome;
let job; // paper 003's job submitted from the form

before(async () => {
  server = await startServer();
  chrome = await startBrowser();
});
after(async () => {
  if (chrome) await chrome.close();
  if (server) server.stop();
});

/** The viewport position of a data point of the front plot. */
async function frontPixel(page, x, y) {
  return page.evaluate(([x, y]) => {
    const gd = document.getElementById("front-plot");
    const fl = gd._fullLayout;
    const r = gd.getBoundingClientRect();
    return [r.left + fl._size.l + fl.xaxis.l2p(x), r.top + fl._size.t + fl.yaxis.l2p(y)];
  }, [x, y]);
}

async function hoverText(page, x, y) {
  await page.mouse.move(5, 5);
  await page.waitForFunction(() => !document.querySelector("#front-plot .hoverlayer .hovertext"));
  const [px, py] = await frontPixel(page, x, y);
  await page.mouse.move(px, py);
  const label = page.locator("#front-plot .hoverlayer .hovertext");
  try {
    await label.first().waitFor({ timeout: 5000 });
  } catch (e) {
    await shot(page, "hover-missed");
    throw new Error(`no hover label at (${x}, ${y}) = pixel (${px}, ${py})`);
  }
  // The tooltip, and the details panel that lists everything at the hovered place.
  return (await label.first().textContent()) + "\n" + (await page.locator("#point-details").textContent());
}

test("paper 003's study submitted from the form unchanged runs to done and equals the API's run of the example", async () => {
  const { page, problems } = await newPage(chrome.browser);
  await page.goto(server.url + "/");
  await page.getByRole("heading", { name: "Jobs" }).waitFor();
  await shot(page, "01-jobs-empty");
  await page.getByRole("link", { name: "New study" }).first().click();
  await page.locator("#study-form").waitFor();
  await shot(page, "02-new-study");
  await page.getByRole("button", { name: "Start the study" }).click();
  await page.waitForURL(/\/jobs\/\d+$/);
  const id = Number(page.url().match(/\/jobs\/(\d+)$/)[1]);
  await waitJobPage(page, "done");
  await shot(page, "03-job-done");
  await shot(page, "04-job-full", true);

  // The same study through the API, from the example file.
  const viaApi = await server.api("/v1/jobs", { method: "POST", json: example("ev-cornering.json") });
  await server.waitDone(viaApi.id);
  const a = await server.api(`/v1/jobs/${id}/recommendations`);
  const b = await server.api(`/v1/jobs/${viaApi.id}/recommendations`);
  assert.deepEqual(a.recommendations.map((r) => r.parameters), b.recommendations.map((r) => r.parameters));
  assert.equal((await server.api(`/v1/jobs/${id}`)).seed, 2025);
  // The jobs page lists it as done.
  await page.goto(server.url + "/");
  await page.locator(`#jobs a[href="/jobs/${id}"]`).waitFor();
  await shot(page, "05-jobs-list");
  job = id;
  assert.deepEqual(problems, []);
});

test("hovering every point of the front, and every sample, shows its parameters with units and its scores", async () => {
  assert.ok(job, "needs the first test's job");
  const { page, problems } = await newPage(chrome.browser);
  await page.goto(`${server.url}/jobs/${job}`);
  await waitJobPage(page, "done");
  await page.locator("#front-plot").scrollIntoViewIfNeeded();
  const front = await server.api(`/v1/jobs/${job}/pareto`);
  const samples = (await server.api(`/v1/jobs/${job}/samples`)).samples;
  assert.ok(front.points.length > 50, `${front.points.length} front points`);
  for (const p of front.points) {
    const text = await hoverText(page, p.handling, p.comfort);
    for (const q of p.parameters) {
      assert.ok(text.includes(`${q.name} = ${num(q.value)} ${q.unit}`), `point ${JSON.stringify(p.sample_index ?? p.ratio_handling)} (${p.method}): ${q.name} ${q.value} not in «${text}»`);
    }
    assert.ok(text.includes(`handling = ${num(p.handling)}`), text);
  }
  await shot(page, "06-front-hover");
  for (const s of samples) {
    const text = await hoverText(page, s.scores.handling, s.scores.comfort);
    assert.ok(text.includes(`Sample ${s.index}`), text);
    for (const [name, v] of Object.entries(s.params)) assert.ok(text.includes(`${name} = ${num(v)}`), `${name} of sample ${s.index} in «${text}»`);
    for (const r of s.responses) assert.ok(text.includes(`${r.name} = ${num(r.value)} ${r.unit}`), `${r.name} of sample ${s.index}`);
  }
  assert.deepEqual(problems, []);
});

test("the ratio slider, moved by keyboard, shows the recommendation GET .../recommendations?ratios= gives", async () => {
  const { page, problems } = await newPage(chrome.browser);
  await page.goto(`${server.url}/jobs/${job}`);
  await waitJobPage(page, "done");
  const slider = page.locator("#ratio-slider");
  await slider.focus();
  const start = Number(await slider.inputValue());
  const target = 0.3;
  for (let i = 0; i < Math.round((start - target) * 100); i++) await page.keyboard.press("ArrowLeft");
  await page.locator('#selected-recommendation[data-ratio="0.30"]').waitFor();
  await shot(page, "07-slider-0.30");
  const api = (await server.api(`/v1/jobs/${job}/recommendations?ratios=0.30:0.70`)).recommendations[0];
  for (const p of api.parameters) {
    const shown = await page.locator(`#selected-recommendation tr[data-name="${p.name}"] td[data-value]`).getAttribute("data-value");
    assert.equal(Number(shown), p.value, p.name);
  }
  const card = await page.locator("#selected-recommendation").textContent();
  assert.ok(card.includes(`${num(api.predicted.total.mean)} ± ${num(api.predicted.total.sd)}`), card);
  assert.deepEqual(problems, []);
});

test("each CSV download is the API's CSV", async () => {
  const { page, problems } = await newPage(chrome.browser);
  await page.goto(`${server.url}/jobs/${job}`);
  await waitJobPage(page, "done");
  for (const [what, path] of [["samples", "samples"], ["recommendations", "recommendations"], ["pareto", "pareto"], ["surrogates", "surrogates"]]) {
    const [dl] = await Promise.all([page.waitForEvent("download"), page.locator(`#csv-${what}`).click()]);
    assert.equal(dl.suggestedFilename(), `job-${job}-${what}.csv`);
    const got = readFileSync(await dl.path(), "utf8");
    const want = await server.api(`/v1/jobs/${job}/${path}?format=csv`);
    assert.equal(got, want, what);
    assert.ok(got.split("\n").length > 3, what);
  }
  assert.deepEqual(problems, []);
});

test("each surrogate's Sobol indices and main effects are plotted as GET .../surrogates serves them", async () => {
  const { page, problems } = await newPage(chrome.browser);
  await page.goto(`${server.url}/jobs/${job}`);
  await waitJobPage(page, "done");
  const api = (await server.api(`/v1/jobs/${job}/surrogates`)).surrogates;
  assert.ok(api.length > 0);
  for (const [k, s] of api.entries()) {
    const sens = s.sensitivity;
    assert.equal(sens.inputs.length, s.inputs.length, s.objective);
    await page.locator(`#sens-${k} .plot .main-svg`).nth(1).waitFor();
    const drawn = await page.evaluate((k) => [...document.querySelectorAll(`#sens-${k} .plot`)].map((gd) => gd.data.map((t) => ({ x: t.x, y: t.y, err: t.error_y ? t.error_y.array : null }))), k);
    assert.equal(drawn.length, 2, `${s.objective}: the bars and the main effects`);
    const [bars, effects] = drawn;
    assert.deepEqual(bars[0].x, sens.inputs);
    assert.deepEqual(bars[0].y, sens.first_order);
    assert.deepEqual(bars[0].err, sens.first_order_sd);
    assert.deepEqual(bars[1].y, sens.total);
    assert.deepEqual(bars[1].err, sens.total_sd);
    // Per input: the band's upper edge, its lower edge, and the mean curve.
    assert.equal(effects.length, 3 * sens.main_effects.length);
    for (const [i, m] of sens.main_effects.entries()) {
      assert.deepEqual(effects[3 * i].y, m.hi);
      assert.deepEqual(effects[3 * i + 1].y, m.lo);
      assert.deepEqual(effects[3 * i + 2].x, m.x);
      assert.deepEqual(effects[3 * i + 2].y, m.mean);
    }
  }
  await page.locator("#sens-0").scrollIntoViewIfNeeded();
  await shot(page, "07b-sensitivity");
  assert.deepEqual(problems, []);
});

test("a bad form value shows the API's detail next to the field it names", async () => {
  const { page, problems } = await newPage(chrome.browser);
  await page.goto(`${server.url}/new?model=ev-cornering`);
  await page.locator("#study-form").waitFor();
  await page.getByLabel("Samples").fill("0");
  await page.getByRole("button", { name: "Start the study" }).click();
  await page.locator("#form-error").waitFor();
  const samples = page.getByLabel("Samples");
  assert.equal(await samples.getAttribute("aria-invalid"), "true");
  const err = await page.locator(`#${await samples.getAttribute("id")}-err`).textContent();
  assert.match(err, /allowed range/);
  assert.ok((await page.locator("#form-error").textContent()).includes("plan.samples"));
  await shot(page, "08-form-error");
  // The 422 is a console error of the browser's network log, not of the page's code.
  assert.deepEqual(problems.filter((p) => !p.includes("422")), []);
});

/** An external job with two parameters and two responses. */
function externalJob(units = { acc: "m/s^2", roll: "deg" }) {
  return {
    model: "external",
    external: {
      parameters: [{ name: "k", unit: "N/m", low: 1000, high: 5000 }, { name: "c", unit: "N s/m", low: 100, high: 900 }],
      responses: [{ name: "acc", unit: units.acc }, { name: "roll", unit: units.roll }],
    },
    objectives: { handling: [{ response: "roll", weight: 1, sense: "minimize" }], comfort: [{ response: "acc", weight: 1, sense: "minimize" }] },
    plan: { samples: 8, seed: 11 },
  };
}

/** Measured responses of a sample: a smooth function of its parameters. */
function measure(s) {
  const k = s.params.k / 1000;
  const c = s.params.c / 100;
  return { acc: 0.2 * k + 1 / c, roll: 4 / k + 0.05 * c };
}

test("an external job: a CSV with one bad cell is refused by line and column, a good one makes the front appear", async () => {
  const created = await server.api("/v1/jobs", { method: "POST", json: externalJob() });
  const { page, problems } = await newPage(chrome.browser);
  await page.goto(`${server.url}/jobs/${created.id}`);
  await waitJobPage(page, "running");
  await page.locator("#pending-table").waitFor();
  await shot(page, "09-external-pending");
  const pending = (await server.api(`/v1/jobs/${created.id}/samples?status=pending`)).samples;
  const rows = pending.map((s) => { const m = measure(s); return `${s.index},${m.acc},${m.roll}`; });
  const bad = ["sample_index,acc [m/s^2],roll [deg]", ...rows];
  bad[2] = bad[2].replace(/,[^,]*$/, ",12..5");
  await page.locator("#results-file").setInputFiles({ name: "bad.csv", mimeType: "text/csv", buffer: Buffer.from(bad.join("\n") + "\n") });
  await page.locator("#upload-error").waitFor();
  assert.equal(await page.locator("#upload-error-place").textContent(), "line 3, column roll");
  assert.equal((await server.api(`/v1/jobs/${created.id}`)).progress.samples_done, 0, "nothing stored");
  await shot(page, "10-external-bad-cell");
  const good = ["sample_index,acc [m/s^2],roll [deg]", ...rows].join("\n") + "\n";
  await page.locator("#results-file").setInputFiles({ name: "good.csv", mimeType: "text/csv", buffer: Buffer.from(good) });
  await page.locator("#upload-result .notice.good").waitFor();
  await server.waitDone(created.id);
  await waitJobPage(page, "done", 60000);
  await page.locator("#front-plot").waitFor();
  const n = await page.evaluate(() => document.getElementById("front-plot").data.find((t) => t.name === "samples" || t.name === "evaluated front").x.length);
  assert.ok(n > 0);
  await shot(page, "11-external-front");
  // 422: the refused file; 409: results asked for while the first fit is being computed.
  assert.deepEqual(problems.filter((p) => !p.includes("422") && !p.includes("409")), []);
});

test("names, units and reasons containing markup are shown as text and run nothing", async () => {
  const job = externalJob({ acc: "<img src=x onerror=alert(1)>", roll: "<script>alert(2)</script>" });
  const created = await server.api("/v1/jobs", { method: "POST", json: job });
  const pending = (await server.api(`/v1/jobs/${created.id}/samples?status=pending`)).samples;
  const reason = "<script>alert(3)</script><img src=x onerror=alert(4)>";
  await server.api(`/v1/jobs/${created.id}/samples/${pending[0].index}/fail`, { method: "POST", json: { reason } });
  await server.api(`/v1/jobs/${created.id}/responses`, { method: "POST", json: { results: pending.slice(1).map((s) => ({ sample_index: s.index, responses: measure(s) })) } });
  await server.waitDone(created.id);
  const { page, problems } = await newPage(chrome.browser);
  await page.goto(`${server.url}/jobs/${created.id}`);
  await waitJobPage(page, "done");
  const body = await page.locator("body").textContent();
  assert.ok(body.includes(reason), "the reason is shown as text");
  assert.ok(body.includes("<img src=x onerror=alert(1)>"), "the unit is shown as text");
  const s = pending[1];
  const text = await hoverText(page, ...(await page.evaluate((i) => {
    const t = document.getElementById("front-plot").data.find((d) => d.name === "hover");
    const k = t.text.findIndex((x) => x.includes(`Sample ${i}`));
    return [t.x[k], t.y[k]];
  }, s.index)));
  assert.ok(text.includes("<script>alert(2)</script>"), text);
  assert.equal(await page.locator('img[src="x"]').count(), 0);
  assert.equal(await page.evaluate(() => document.querySelectorAll("script:not([src])").length), 0);
  await shot(page, "12-xss-as-text");
  assert.deepEqual(problems, []);
});
