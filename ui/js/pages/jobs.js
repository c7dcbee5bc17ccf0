// "/": the jobs, newest first, with live progress; filter by status (server) and text.
import { h, replace, badge, progressBar, field } from "../dom.js";
import { api } from "../api.js";
import { when } from "../format.js";

const STATUSES = ["queued", "running", "fitting", "done", "failed", "cancelled"];
const PAGE = 50;

export async function render(q) {
  const state = { status: q.get("status") || "", text: q.get("q") || "", offset: Number(q.get("offset") || 0) };
  const status = h("select", { id: "filter-status" },
    h("option", { value: "" }, "any"), STATUSES.map((s) => h("option", { value: s, selected: s === state.status }, s)));
  const text = h("input", { id: "filter-text", type: "search", value: state.text, placeholder: "model, scenario or id" });
  const body = h("tbody");
  const summary = h("p", { class: "muted", "aria-live": "polite" });
  const pager = h("div", { class: "row" });
  let timer = null;
  let last = null;

  const syncUrl = () => {
    const p = new URLSearchParams();
    if (state.status) p.set("status", state.status);
    if (state.text) p.set("q", state.text);
    if (state.offset) p.set("offset", String(state.offset));
    const url = "/" + (p.toString() ? "?" + p : "");
    history.replaceState(null, "", url);
  };

  const draw = () => {
    if (!last) return;
    const t = state.text.toLowerCase();
    const rows = last.jobs.filter((j) => !t || String(j.id) === t || j.model.toLowerCase().includes(t)
      || String(j.request.scenario || "").toLowerCase().includes(t));
    replace(body, rows.map((j) => h("tr", null,
      h("td", { class: "num" }, h("a", { href: `/jobs/${j.id}`, "data-link": "" }, `#${j.id}`)),
      h("td", null, j.model),
      h("td", null, j.request.scenario || "–"),
      h("td", null, badge(j.status), j.awaiting_results ? h("span", { class: "muted small" }, " awaiting results") : null),
      h("td", null, progressBar(j.progress), " ", h("span", { class: "small mono" }, `${j.progress.samples_done}/${j.progress.samples_total}`),
        j.progress.samples_failed ? h("span", { class: "small error" }, ` ${j.progress.samples_failed} failed`) : null),
      h("td", { class: "num" }, String(j.progress.samples_total)),
      h("td", null, when(j.created_at)),
    )));
    if (!rows.length) replace(body, h("tr", null, h("td", { colspan: 7, class: "muted" },
      last.total ? "No job on this page matches." : "No jobs yet: start a new study.")));
    replace(summary, `${last.total} job${last.total === 1 ? "" : "s"}${state.status ? " " + state.status : ""}; showing ${last.jobs.length ? state.offset + 1 : 0}–${state.offset + last.jobs.length}.`);
    replace(pager,
      h("button", { type: "button", disabled: state.offset === 0, on: { click: () => { state.offset = Math.max(0, state.offset - PAGE); load(); } } }, "Newer"),
      h("button", { type: "button", disabled: state.offset + PAGE >= last.total, on: { click: () => { state.offset += PAGE; load(); } } }, "Older"));
  };

  const load = async () => {
    clearTimeout(timer);
    const p = new URLSearchParams({ limit: String(PAGE), offset: String(state.offset) });
    if (state.status) p.set("status", state.status);
    syncUrl();
    last = await api("/v1/jobs?" + p);
    draw();
    if (last.jobs.some((j) => ["queued", "running", "fitting"].includes(j.status))) {
      timer = setTimeout(() => load().catch(() => {}), 1500);
    }
  };

  status.addEventListener("change", () => { state.status = status.value; state.offset = 0; load(); });
  text.addEventListener("input", () => { state.text = text.value.trim(); syncUrl(); draw(); });

  await load();
  const el = h("section", null,
    h("div", { class: "row" }, h("h1", null, "Jobs"), h("span", { class: "grow" }),
      h("a", { class: "button primary", href: "/new", "data-link": "" }, "New study")),
    h("div", { class: "filters" }, field("Status", status), field("Filter", text)),
    summary,
    h("div", { class: "table-wrap" }, h("table", { id: "jobs" },
      h("thead", null, h("tr", null, h("th", null, "Job"), h("th", null, "Model"), h("th", null, "Scenario"),
        h("th", null, "Status"), h("th", null, "Progress"), h("th", { class: "num" }, "Samples"), h("th", null, "Created"))),
      body)),
    pager);
  return { el, title: "Jobs", dispose: () => clearTimeout(timer) };
}
