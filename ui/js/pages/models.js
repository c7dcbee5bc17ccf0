// "/models" and "/models/{name}": the catalogue of built-in models and simulator commands.
import { h } from "../dom.js";
import { api } from "../api.js";
import { num } from "../format.js";

export async function renderList() {
  const { models } = await api("/v1/models");
  const el = h("section", null, h("h1", null, "Models"),
    h("p", { class: "muted" }, "Built-in vehicle models from the papers, and the simulator commands this server's configuration registers."),
    h("div", { class: "cards" }, models.map((m) => h("article", { class: "card" },
      h("h2", null, h("a", { href: `/models/${encodeURIComponent(m.name)}`, "data-link": "" }, m.name), " ",
        h("span", { class: "badge" }, m.kind)),
      h("p", null, m.title || ""),
      h("dl", { class: "kv small" },
        h("dt", null, "Parameters"), h("dd", null, String(m.parameters.length)),
        h("dt", null, "Scenarios"), h("dd", null, m.scenarios.length ? m.scenarios.map((s) => s.name).join(", ") : "–"),
        h("dt", null, "Responses"), h("dd", null, String(m.responses.length)),
        h("dt", null, "Source"), h("dd", null, m.source || "–")),
      h("div", { class: "row" }, h("a", { class: "button", href: `/new?model=${encodeURIComponent(m.name)}`, "data-link": "" }, "New study"))))));
  return { el, title: "Models" };
}

function objectivesTable(o) {
  if (!o) return h("p", { class: "muted" }, "No default objectives: a job states its own.");
  const rows = [];
  for (const part of ["handling", "comfort"]) {
    for (const t of o[part] || []) rows.push(h("tr", null, h("td", null, part), h("td", { class: "mono" }, t.response),
      h("td", null, t.sense), h("td", { class: "num" }, num(t.weight))));
  }
  return h("table", null, h("thead", null, h("tr", null, h("th", null, "Score"), h("th", null, "Response"), h("th", null, "Sense"), h("th", { class: "num" }, "Weight"))), h("tbody", null, rows));
}

function responsesTable(rs) {
  return h("table", null, h("thead", null, h("tr", null, h("th", null, "Response"), h("th", null, "Unit"), h("th", null, "Description"))),
    h("tbody", null, rs.map((r) => h("tr", null, h("td", { class: "mono" }, r.name), h("td", null, r.unit), h("td", null, r.description || "")))));
}

function settingsTable(ss) {
  if (!ss.length) return h("p", { class: "muted" }, "No settings.");
  return h("table", null, h("thead", null, h("tr", null, h("th", null, "Setting"), h("th", null, "Kind"), h("th", null, "Default"), h("th", null, "Allowed"), h("th", null, "Description"))),
    h("tbody", null, ss.map((s) => h("tr", null, h("td", { class: "mono" }, s.name), h("td", null, s.kind),
      h("td", null, s.kind === "number" ? `${num(s.default)} ${s.unit || ""}` : s.kind === "choice" ? s.default : `${s.default.x.length} points`),
      h("td", null, s.kind === "number" ? `${num(s.min_allowed)} … ${num(s.max_allowed)} ${s.unit || ""}` : s.kind === "choice" ? s.options.join(", ")
        : `${s.x.name} [${s.x.unit}] ${num(s.x.min_allowed)}…${num(s.x.max_allowed)}; ${s.y.name} [${s.y.unit}] ${num(s.y.min_allowed)}…${num(s.y.max_allowed)}; ≤ ${s.max_points} points`),
      h("td", null, s.description || "")))));
}

export async function renderOne(name) {
  const m = await api(`/v1/models/${encodeURIComponent(name)}`);
  const el = h("section", null,
    h("div", { class: "row" }, h("h1", null, m.name), h("span", { class: "badge" }, m.kind), h("span", { class: "grow" }),
      h("a", { class: "button primary", href: `/new?model=${encodeURIComponent(m.name)}`, "data-link": "" }, "New study")),
    h("p", null, m.title || ""),
    h("p", { class: "muted" }, "Source: ", m.source || "–"),
    (m.studies && m.studies.length) ? [h("h2", null, "Paper studies"), h("ul", null, m.studies.map((s) => h("li", null,
      h("a", { href: `/new?model=${encodeURIComponent(m.name)}&study=${encodeURIComponent(s.name)}`, "data-link": "" }, s.name), " – ", s.title)))] : null,
    h("h2", null, "Parameters"),
    h("div", { class: "table-wrap" }, h("table", { id: "model-parameters" },
      h("thead", null, h("tr", null, h("th", null, "Parameter"), h("th", null, "Unit"), h("th", { class: "num" }, "Default low"), h("th", { class: "num" }, "Default high"),
        h("th", { class: "num" }, "Nominal"), h("th", null, "Allowed"), h("th", null, "Description"))),
      h("tbody", null, m.parameters.map((p) => h("tr", null, h("td", { class: "mono" }, p.name), h("td", null, p.unit),
        h("td", { class: "num" }, num(p.default_low)), h("td", { class: "num" }, num(p.default_high)), h("td", { class: "num" }, num(p.nominal)),
        h("td", { class: "small" }, `${num(p.min_allowed)} … ${num(p.max_allowed)}`), h("td", null, p.description || "")))))),
    m.vehicle && m.vehicle.length ? [h("h2", null, "Vehicle data"),
      h("div", { class: "table-wrap" }, h("table", null,
        h("thead", null, h("tr", null, h("th", null, "Value"), h("th", null, "Unit"), h("th", { class: "num" }, "Default"), h("th", null, "Allowed"), h("th", null, "Description"))),
        h("tbody", null, m.vehicle.map((v) => h("tr", null, h("td", { class: "mono" }, v.name), h("td", null, v.unit), h("td", { class: "num" }, num(v.default)),
          h("td", { class: "small" }, `${num(v.min_allowed)} … ${num(v.max_allowed)}`), h("td", null, v.description || ""))))))] : null,
    m.scenarios.length ? [h("h2", null, "Scenarios"), m.scenarios.map((s) => h("div", { class: "panel" },
      h("h3", { class: "mono" }, s.name), h("p", null, s.description || ""),
      h("h3", null, "Settings"), settingsTable(s.settings),
      h("h3", null, "Responses"), responsesTable(s.responses),
      h("h3", null, "Default objectives"), objectivesTable(s.default_objectives)))]
      : [h("h2", null, "Responses"), responsesTable(m.responses), h("h2", null, "Default objectives"), objectivesTable(m.default_objectives)],
  );
  return { el, title: m.name };
}
