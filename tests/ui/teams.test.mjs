// Signing in with a team's key: kept for the tab only, sent as a Bearer header, and only that
// team's jobs are shown.
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { startServer, startBrowser, newPage, shot, example } from "./harness.mjs";

let server;
let chrome;
before(async () => {
  server = await startServer({ teams: ["alpha", "beta"] });
  chrome = await startBrowser();
});
after(async () => {
  if (chrome) await chrome.close();
  if (server) server.stop();
});

test("a team signs in with its key and sees its jobs, not another team's; the key stays out of URLs and localStorage", async () => {
  const small = { ...example("ev-cornering.json"), plan: { samples: 6, seed: 3, iterations: 200 } };
  const mine = await server.api("/v1/jobs", { method: "POST", json: small, key: server.keys.alpha });
  const theirs = await server.api("/v1/jobs", { method: "POST", json: small, key: server.keys.beta });
  const { page, problems } = await newPage(chrome.browser);
  const urls = [];
  page.on("request", (r) => urls.push(r.url()));
  await page.goto(server.url + "/");
  const dialog = page.getByRole("dialog", { name: "Sign in" });
  await dialog.waitFor();
  await shot(page, "13-sign-in");
  // A wrong key is refused and asked for again.
  await page.getByLabel("API key").fill("sprung_not_a_key");
  await page.getByRole("button", { name: "Sign in" }).click();
  await page.locator("#signin-error", { hasText: "refused" }).waitFor();
  await page.getByLabel("API key").fill(server.keys.alpha);
  await page.getByRole("button", { name: "Sign in" }).click();
  await page.locator(`#jobs a[href="/jobs/${mine.id}"]`).waitFor();
  assert.equal(await page.locator(`#jobs a[href="/jobs/${theirs.id}"]`).count(), 0);
  // Another team's job answers like a missing one.
  await page.goto(`${server.url}/jobs/${theirs.id}`);
  await page.getByText(`no job with id '${theirs.id}'`).waitFor();
  await shot(page, "14-other-teams-job");
  const storage = await page.evaluate(() => ({ local: Object.keys(localStorage), session: sessionStorage.getItem("sprung.apiKey") }));
  assert.deepEqual(storage.local, []);
  assert.equal(storage.session, server.keys.alpha);
  assert.ok(urls.every((u) => !u.includes(server.keys.alpha)), "the key is in no URL");
  assert.ok(!server.log().includes(server.keys.alpha), "the key is in no server log line");
  // A new tab (a new context) has no key and asks again.
  const other = await newPage(chrome.browser);
  await other.page.goto(server.url + "/");
  await other.page.getByRole("dialog", { name: "Sign in" }).waitFor();
  // 401s are the browser's network log of the asks, and the 404 the other team's job.
  assert.deepEqual(problems.filter((p) => !/40[14]/.test(p)), []);
});
