// "/jobs/{id}": live progress, then the front with a ratio slider, the recommendations, the
// surrogates' leave-one-out plots, the design and the samples; external jobs get the
// ask/tell tools (external.js).
import { h, replace, badge, progressBar, saveBlob, field } from "../dom.js";
import { api, Problem, idempotencyKey } from "../api.js";
import { num, pct, when, ratio as ratioText, withUnit } from "../format.js";
import { plot, baseLayout, label, merge, loadPlotly, labelLines } from "../plots.js";
import { go } from "../main.js";
import { externalPanel } from "./external.js";

const ACTIVE = ["queued", "running", "fitting"];
const SCORE_AXIS = "score (1 = best sample)";
const COLORS = { sample: "#7a8694", infeasible: "#a4262c", evaluated: "#1b1f24", ws: "#1f4e79", tch: "#2a8c82", rec: "#d97706", sel: "#f2b134" };

const paramLines = (params, units) => params.map((p) => [p.name, p.value, p.unit ?? units[p.name]]);

export async function render(id) {
  const plotly = loadPlotly();
  const st = { id, job: await api(`/v1/jobs/${id}`), samples: null, results: null, selH: null, timer: null, alive: true, lastKey: "" };
  const head = h("div");
  const notice = h("div", { "aria-live": "polite" });
  const sections = {
    front: h("section", { id: "front" }),
    recs: h("section", { id: "recommendations" }),
    surr: h("section", { id: "surrogates" }),
    design: h("section", { id: "design" }),
    samples: h("section", { id: "samples" }),
    ext: h("section", { id: "drive" }),
    extend: h("section", { id: "extend" }),
  };
  const external = () => st.job.model === "external";
  const toc = h("nav", { class: "toc", "aria-label": "Sections" });

  const download = async (what, path) => {
    try {
      const blob = await api(path, { blob: true, headers: { Accept: "text/csv" } });
      saveBlob(blob, `job-${id}-${what}.csv`);
    } catch (e) {
      replace(notice, h("div", { class: "notice bad" }, e.detail || String(e)));
    }
  };
  const csvButton = (what, path, labelText) => h("button", { type: "button", class: "small", id: `csv-${what}`,
    on: { click: () => download(what, path) } }, labelText || `Download ${what} CSV`);

  const drawHead = () => {
    const j = st.job;
    const p = j.progress;
    const inflight = p.samples_in_flight;
    const actions = [];
    if (ACTIVE.includes(j.status) && !j.cancel_requested) {
      actions.push(h("button", { type: "button", id: "cancel", class: "danger", on: { click: async () => {
        if (!confirm(`Cancel job ${id}? Samples done so far stay stored.`)) return;
        try { st.job = await api(`/v1/jobs/${id}/cancel`, { method: "POST" }); refresh(); } catch (e) { replace(notice, h("div", { class: "notice bad" }, e.detail)); }
      } } }, "Cancel"));
    }
    if (!["running", "fitting"].includes(j.status)) {
      actions.push(h("button", { type: "button", id: "delete", class: "danger", on: { click: async () => {
        if (!confirm(`Delete job ${id} and all its samples and results? This cannot be undone.`)) return;
        try { await api(`/v1/jobs/${id}`, { method: "DELETE" }); go("/"); } catch (e) { replace(notice, h("div", { class: "notice bad" }, e.detail)); }
      } } }, "Delete"));
    }
    replace(head,
      h("div", { class: "row" }, h("h1", null, `Job ${j.id}`), badge(j.status), j.awaiting_results ? h("span", { class: "badge pending" }, "awaiting results") : null,
        j.cancel_requested && ACTIVE.includes(j.status) ? h("span", { class: "badge" }, "cancelling") : null, h("span", { class: "grow" }), actions),
      h("p", null, h("span", { class: "mono" }, j.model), j.request.scenario ? [" · scenario ", h("span", { class: "mono" }, j.request.scenario)] : null,
        ` · ${j.request.parameters.length} parameters · seed ${j.seed} · created ${when(j.created_at)}`,
        j.finished_at ? ` · finished ${when(j.finished_at)}` : ""),
      h("div", { class: "row", id: "progress" }, progressBar(p, true),
        h("span", { class: "counts" }, h("span", null, `${p.samples_done} done`), h("span", { class: p.samples_failed ? "error" : "" }, `${p.samples_failed} failed`),
          h("span", null, `${p.samples_pending} pending`), inflight !== undefined ? h("span", null, `${inflight} in flight`) : null,
          h("span", { class: "muted" }, `of ${p.samples_total}`))),
      j.error ? h("div", { class: "notice bad" }, "Job error: ", j.error) : null);
    replace(toc, [["front", "Front"], ["recommendations", "Recommendations"], ["surrogates", "Surrogates"], ["design", "Design"], ["samples", "Samples"],
      ...(external() ? [["drive", "Drive the samples"]] : []), ["extend", "Extend"]].map(([a, t]) => h("a", { href: `#${a}` }, t)));
  };

  const loadResults = async () => {
    try {
      const [front, recs, surr] = await Promise.all([
        api(`/v1/jobs/${id}/pareto`), api(`/v1/jobs/${id}/recommendations`), api(`/v1/jobs/${id}/surrogates`)]);
      st.results = { front, recs: recs.recommendations, surr: surr.surrogates };
    } catch (e) {
      if (e instanceof Problem && e.status === 409) { st.results = null; st.resultsWhy = e.detail; } else throw e;
    }
  };

  const units = () => (st.samples && st.samples.parameter_units) || {};

  // --- the front ---------------------------------------------------------------------
  const frontBox = h("div", { class: "plot-box", id: "front-plot-box" });
  const slider = h("input", { type: "range", min: 0, max: 1, step: 0.01, id: "ratio-slider" });
  const sliderOut = h("output", { for: "ratio-slider", id: "ratio-value" });
  const selCard = h("div", { id: "selected-recommendation" });
  const selCache = new Map();
  let selTimer = null;

  const sampleLabel = (s, extra) => label(`Sample ${s.index}${extra ? " · " + extra : ""}`, [
    ["scores", [["handling", s.scores.handling], ["comfort", s.scores.comfort]]],
    ["parameters", Object.entries(s.params).map(([k, v]) => [k, v, units()[k]])],
    ["responses", s.responses.map((r) => [r.name, r.value, r.unit])],
  ]);
  const recLabel = (r, title) => label(`${title || "Recommendation at " + ratioText(r.ratio)}: total ${num(r.predicted.total.mean)} ± ${num(r.predicted.total.sd)}${r.verification ? ", verified " + num(r.verification.total) : ""}`, [
    ["predicted scores (mean ± sd)", [["handling", `${num(r.predicted.handling.mean)} ± ${num(r.predicted.handling.sd)}`], ["comfort", `${num(r.predicted.comfort.mean)} ± ${num(r.predicted.comfort.sd)}`]]],
    ["parameters", paramLines(r.parameters, units())],
    ["verification run", r.verification ? [["handling", r.verification.handling], ["comfort", r.verification.comfort]] : [["", r.verification_note || "none"]]],
  ]);

  const frontTraces = (sel) => {
    const traces = [];
    const front = st.results ? st.results.front : null;
    const onFront = new Set(front ? front.points.filter((p) => p.source === "evaluated").map((p) => p.sample_index) : []);
    const done = (st.samples ? st.samples.samples : []).filter((s) => s.scores);
    const cat = (name, pts, marker, extra) => traces.push(Object.assign({ type: "scatter", mode: "markers", name, x: pts.map((p) => p.x), y: pts.map((p) => p.y),
      text: pts.map((p) => p.text), hoverinfo: "skip", marker }, extra || {}));
    const pt = (s, extra) => ({ x: s.scores.handling, y: s.scores.comfort, text: sampleLabel(s, extra) });
    cat("samples", done.filter((s) => s.feasible !== false && !onFront.has(s.index)).map((s) => pt(s, "evaluated")),
      { color: COLORS.sample, size: 8, line: { color: "#fff", width: 0.5 } });
    const inf = done.filter((s) => s.feasible === false);
    if (inf.length) cat("infeasible samples", inf.map((s) => pt(s, "evaluated, infeasible" + (onFront.has(s.index) ? ", on the front" : ""))),
      { color: COLORS.infeasible, size: 9, symbol: "x" });
    if (front) {
      const ev = done.filter((s) => onFront.has(s.index) && s.feasible !== false);
      cat("evaluated front", ev.map((s) => pt(s, "evaluated, on the front")), { color: COLORS.evaluated, size: 11, symbol: "circle-open", line: { width: 2.5 } });
      for (const [method, name, color, mode] of [["weighted_sum", "predicted front (weighted sum)", COLORS.ws, "lines+markers"], ["tchebycheff", "predicted front (Tchebycheff)", COLORS.tch, "markers"]]) {
        const pts = front.points.filter((p) => p.source === "predicted" && p.method === method)
          .sort((a, b) => a.handling - b.handling)
          .map((p) => ({ x: p.handling, y: p.comfort, text: label(`Predicted front point (${method.replace("_", " ")}) at handling weight ${num(p.ratio_handling, 3)}`, [
            ["predicted scores", [["handling", p.handling], ["comfort", p.comfort]]],
            ["parameters", paramLines(p.parameters, units())]]) }));
        if (pts.length) cat(name, pts, { color, size: 6, symbol: method === "tchebycheff" ? "diamond" : "circle" }, { mode, line: { color, width: 1.5 } });
      }
      cat("recommendations", st.results.recs.map((r) => ({ x: r.predicted.handling.mean, y: r.predicted.comfort.mean, text: recLabel(r) })),
        { color: COLORS.rec, size: 13, symbol: "star", line: { color: "#7a4300", width: 1 } });
    }
    if (sel) {
      cat("selected ratio", [{ x: sel.predicted.handling.mean, y: sel.predicted.comfort.mean, text: recLabel(sel, `Selected: ${ratioText(sel.ratio)}`) }],
        { color: COLORS.sel, size: 20, symbol: "star", line: { color: "#1b1f24", width: 1.5 } },
        { error_x: { type: "data", array: [sel.predicted.handling.sd], color: "#1b1f24" }, error_y: { type: "data", array: [sel.predicted.comfort.sd], color: "#1b1f24" } });
    }
    return traces;
  };

  /** One invisible layer over every visible point: coincident points share one label. */
  const hoverLayer = (traces) => {
    const pts = [];
    for (const t of traces) {
      if (t.visible === "legendonly" || t.visible === false) continue;
      t.x.forEach((x, i) => pts.push({ x, y: t.y[i], text: t.text[i] }));
    }
    const m = merge(pts);
    hoverFull = m.map((p) => p.full);
    return { type: "scatter", mode: "markers", name: "hover", showlegend: false, x: m.map((p) => p.x), y: m.map((p) => p.y), text: m.map((p) => p.text),
      // Small markers: the library counts the pointer inside a marker as distance 0, and
      // ties go to the first point, so big markers would hide their neighbours' labels.
      hoverinfo: "text", marker: { size: 2, color: "rgba(0,0,0,0)" } };
  };

  let frontGd = null;
  let hoverFull = [];
  const details = h("div", { id: "point-details", class: "panel small", "aria-live": "polite" }, h("p", { class: "muted" }, "Point details: hover a point of the front."));
  const showDetails = (i) => {
    const lines = labelLines(hoverFull[i] || "");
    replace(details, h("h3", null, "Point details"), lines.map((l) => (l.bold ? h("div", null, h("strong", null, l.text))
      : l.italic ? h("div", { class: "muted" }, l.text) : h("div", { class: "mono" }, l.text))));
  };
  const drawFront = async (sel) => {
    const traces = frontTraces(sel || st.sel);
    if (frontGd) {
      // Keep the legend's choices.
      const vis = new Map(frontGd.data.map((t) => [t.name, t.visible]));
      for (const t of traces) if (vis.has(t.name)) t.visible = vis.get(t.name);
    }
    traces.push(hoverLayer(traces));
    frontGd = await plot(frontBox, traces, baseLayout({
      xaxis: { title: { text: `handling ${SCORE_AXIS}` }, zeroline: false, gridcolor: "#e6e9ed" },
      yaxis: { title: { text: `comfort ${SCORE_AXIS}` }, zeroline: false, gridcolor: "#e6e9ed" },
      height: 520,
    }), `job-${id}-front`);
    frontGd.id = "front-plot";
    if (!frontGd.dataset.wired) {
      frontGd.dataset.wired = "1";
      frontGd.on("plotly_hover", (ev) => {
        const p = ev.points.find((q) => q.data.name === "hover");
        if (p) showDetails(p.pointIndex);
      });
      frontGd.on("plotly_legendclick", () => { setTimeout(() => {
        const data = frontGd.data.filter((t) => t.name !== "hover");
        window.Plotly.react(frontGd, [...data, hoverLayer(data)], frontGd.layout);
      }, 0); });
    }
  };

  const drawSelected = (r) => {
    st.sel = r;
    if (!r) { replace(selCard); return; }
    const imp = r.improvement_over_baseline || {};
    replace(selCard, h("div", { class: "panel" },
      h("h3", null, `Recommended at ${ratioText(r.ratio)}`),
      r.feasible_on_surrogate === false ? h("p", { class: "error" }, "No point meets the constraints on the surrogate: this is the least infeasible one.") : null,
      h("table", { class: "selected" }, h("thead", null, h("tr", null, h("th", null, "Parameter"), h("th", { class: "num" }, "Value"), h("th", null, "Unit"))),
        h("tbody", null, r.parameters.map((p) => h("tr", { dataset: { name: p.name } }, h("td", { class: "mono" }, p.name),
          h("td", { class: "num", dataset: { value: String(p.value) } }, num(p.value, 6)), h("td", null, p.unit))))),
      h("dl", { class: "stats" },
        h("dt", null, "predicted total"), h("dd", null, `${num(r.predicted.total.mean)} ± ${num(r.predicted.total.sd)}`),
        h("dt", null, "predicted handling"), h("dd", null, `${num(r.predicted.handling.mean)} ± ${num(r.predicted.handling.sd)}`),
        h("dt", null, "predicted comfort"), h("dd", null, `${num(r.predicted.comfort.mean)} ± ${num(r.predicted.comfort.sd)}`),
        h("dt", null, "verification (h, c, total)"), h("dd", null, r.verification ? `${num(r.verification.handling)}, ${num(r.verification.comfort)}, ${num(r.verification.total)}` : (r.verification_note || "none")),
        h("dt", null, "over the baseline"), h("dd", null, `${pct(imp.verified_total_percent ?? imp.predicted_total_percent)} (${imp.verified_total_percent !== undefined && imp.verified_total_percent !== null ? "verified" : "predicted"})`),
        h("dt", null, "P(better than baseline)"), h("dd", null, r.probability_better_than_baseline === null || r.probability_better_than_baseline === undefined ? "–" : num(r.probability_better_than_baseline, 3)))));
  };

  const selectRatio = async (hw) => {
    const key = hw.toFixed(2);
    const c = Number((1 - hw).toFixed(2));
    sliderOut.textContent = `handling ${key} : comfort ${c.toFixed(2)}`;
    let r = selCache.get(key);
    if (!r) {
      selCard.setAttribute("aria-busy", "true");
      const out = await api(`/v1/jobs/${id}/recommendations?ratios=${key}:${c.toFixed(2)}`);
      r = out.recommendations[0];
      selCache.set(key, r);
      selCard.removeAttribute("aria-busy");
    }
    if (slider.value !== String(hw) && Math.abs(Number(slider.value) - hw) > 1e-9) return;
    drawSelected(r);
    await drawFront(r);
    selCard.dataset.ratio = key;
  };
  slider.addEventListener("input", () => {
    sliderOut.textContent = `handling ${Number(slider.value).toFixed(2)} : comfort ${(1 - Number(slider.value)).toFixed(2)}`;
    clearTimeout(selTimer);
    selTimer = setTimeout(() => selectRatio(Number(slider.value)).catch((e) => replace(selCard, h("p", { class: "error" }, e.detail || String(e)))), 150);
  });

  const drawFrontSection = async () => {
    const s = sections.front;
    if (!st.results) {
      replace(s, h("h2", null, "Pareto front"), h("p", { class: "muted" }, st.resultsWhy || "The front appears when the samples are evaluated and the surrogates fitted."),
        st.samples && st.samples.samples.some((x) => x.scores) ? frontBox : null);
      if (st.samples && st.samples.samples.some((x) => x.scores)) await drawFront(null);
      return;
    }
    const f = st.results.front;
    const nInf = st.samples.samples.filter((x) => x.feasible === false).length;
    replace(s, h("h2", null, "Pareto front"),
      h("p", { class: "muted small" }, `${f.n_samples} evaluated samples${nInf ? `, ${nInf} infeasible (×)` : ""}; predicted front from ${f.sweep_ratios} ratios per method; `,
        "stars are the recommendations at the job's ratios. Hover any point for its parameters, responses and scores.",
        f.weighted_sum_gaps && f.weighted_sum_gaps.length ? ` The weighted sum cannot reach ${f.weighted_sum_gaps.length} stretch(es) of the front (non-convex gaps); the Tchebycheff points fill them.` : ""),
      h("div", { class: "slider" }, h("label", { for: "ratio-slider" }, "Ratio"), slider, sliderOut),
      h("div", { class: "cols" }, frontBox, h("div", null, selCard, details)),
      h("div", { class: "row" }, csvButton("pareto", `/v1/jobs/${id}/pareto?format=csv`, "Download front CSV")));
    if (st.selH === null) {
      const first = st.results.recs[Math.floor(st.results.recs.length / 2)] || st.results.recs[0];
      st.selH = first ? first.ratio.handling : 0.5;
      slider.value = String(st.selH);
      sliderOut.textContent = `handling ${st.selH.toFixed(2)} : comfort ${(1 - st.selH).toFixed(2)}`;
      if (first) { selCache.set(st.selH.toFixed(2), first); drawSelected(first); }
    }
    await drawFront(st.sel);
  };

  // --- recommendations ------------------------------------------------------------------
  const drawRecs = () => {
    const s = sections.recs;
    if (!st.results) { replace(s, h("h2", null, "Recommendations"), h("p", { class: "muted" }, st.resultsWhy || "Not yet.")); return; }
    const recs = st.results.recs;
    const params = recs[0] ? recs[0].parameters : [];
    const base = recs[0] && recs[0].baseline;
    replace(s, h("h2", null, "Recommendations"),
      h("p", { class: "muted small" }, recs[0] ? `${recs[0].method_description}. ${recs[0].surrogate_mode_description}. Scores are ${recs[0].score_unit}.` : ""),
      base ? h("p", { class: "small" }, "Baseline (the nominal setting): ", base.parameters.map((p) => `${p.name} = ${withUnit(p.value, p.unit)}`).join(", "),
        `; handling ${num(base.handling)}, comfort ${num(base.comfort)}.`) : null,
      h("div", { class: "table-wrap" }, h("table", { id: "recommendations-table" },
        h("thead", null, h("tr", null, h("th", null, "Ratio h : c"), params.map((p) => h("th", { class: "num" }, p.name, h("br"), h("span", { class: "muted small" }, p.unit))),
          h("th", { class: "num" }, "Total (pred.)"), h("th", { class: "num" }, "Handling (pred.)"), h("th", { class: "num" }, "Comfort (pred.)"),
          h("th", { class: "num" }, "Verified h / c / total"), h("th", { class: "num" }, "Over baseline"), h("th", { class: "num" }, "P(better)"), h("th", null, "Feasible"))),
        h("tbody", null, recs.map((r) => h("tr", null, h("td", null, `${num(r.ratio.handling, 3)} : ${num(r.ratio.comfort, 3)}`),
          r.parameters.map((p) => h("td", { class: "num" }, num(p.value, 5))),
          h("td", { class: "num" }, `${num(r.predicted.total.mean)} ± ${num(r.predicted.total.sd, 2)}`),
          h("td", { class: "num" }, `${num(r.predicted.handling.mean)} ± ${num(r.predicted.handling.sd, 2)}`),
          h("td", { class: "num" }, `${num(r.predicted.comfort.mean)} ± ${num(r.predicted.comfort.sd, 2)}`),
          h("td", { class: "num" }, r.verification ? `${num(r.verification.handling)} / ${num(r.verification.comfort)} / ${num(r.verification.total)}` : "–"),
          h("td", { class: "num" }, r.improvement_over_baseline ? pct(r.improvement_over_baseline.verified_total_percent ?? r.improvement_over_baseline.predicted_total_percent) : "–"),
          h("td", { class: "num" }, r.probability_better_than_baseline === null || r.probability_better_than_baseline === undefined ? "–" : num(r.probability_better_than_baseline, 3)),
          h("td", null, r.feasible_on_surrogate === false ? "no" : "yes")))))),
      h("div", { class: "row" }, csvButton("recommendations", `/v1/jobs/${id}/recommendations?format=csv`, "Download recommendations CSV")));
  };

  // --- surrogates -----------------------------------------------------------------------
  const drawSurrogates = async () => {
    const s = sections.surr;
    if (!st.results) { replace(s, h("h2", null, "Surrogates"), h("p", { class: "muted" }, st.resultsWhy || "Not yet.")); return; }
    const boxes = [];
    const items = st.results.surr.map((g, k) => {
      const d = g.diagnostics;
      const box = h("div", { class: "plot-box", id: `loo-${k}` });
      const sens = g.sensitivity ? h("div", { class: "plot-box", id: `sens-${k}` }) : null;
      boxes.push([g, box, sens]);
      const name = g.objective || g.response || g.target;
      return h("div", { class: "panel" },
        h("h3", null, `${name} (${g.target})`, d.supported === false ? h("span", { class: "badge failed" }, " not supported by its data") : null),
        h("div", { class: "cols" }, box,
          h("div", null,
            h("dl", { class: "stats" },
              h("dt", null, "LOO Q²"), h("dd", null, num(d.loo_q2)),
              h("dt", null, "LOO RMSE"), h("dd", null, `${num(d.loo_rmse)} ${g.output_unit && g.target !== "score" ? g.output_unit : ""}`),
              h("dt", null, "95 % coverage"), h("dd", null, num(d.loo_coverage_95, 3)),
              h("dt", null, "max |error|"), h("dd", null, num(d.loo_max_abs_error)),
              h("dt", null, "kernel"), h("dd", null, [g.kernel, g.mean_function ? `, ${g.mean_function} mean` : ""].join("")),
              g.model_selection && g.model_selection.runner_up ? [h("dt", null, "chosen over"), h("dd", { class: "model-choice" },
                `${g.model_selection.runner_up.kernel}, ${g.model_selection.runner_up.mean_function} mean (LOO log density ${num(g.model_selection.chosen.loo_log_predictive_density, 3)} against ${num(g.model_selection.runner_up.loo_log_predictive_density, 3)}, of ${g.model_selection.candidates.length} candidates)`)] : null,
              h("dt", null, "noise"), h("dd", null, `${g.noise}, variance ${num(g.noise_variance)}`),
              h("dt", null, "samples"), h("dd", null, String(g.n_samples)),
              h("dt", null, "length scales"), h("dd", null, (g.length_scales_unit_box || []).map((l, i) => `${g.inputs[i]}: ${num(l, 3)}`).join("; ") + " (unit box)")),
            d.warnings && d.warnings.length ? h("ul", { class: "warnings" }, d.warnings.map((w) => h("li", null, w))) : h("p", { class: "muted small" }, "No warnings."))),
        sens);
    });
    replace(s, h("h2", null, "Surrogates"),
      h("p", { class: "muted small" }, "Leave-one-out: each sample predicted by the surrogate fitted without it, with 95 % bars (±1.96 sd). Points on the diagonal are predicted exactly."),
      items, h("div", { class: "row" }, csvButton("surrogates", `/v1/jobs/${id}/surrogates?format=csv`, "Download surrogates CSV")));
    const byIndex = new Map((st.samples ? st.samples.samples : []).map((x) => [x.index, x]));
    for (const [g, box, sens] of boxes) {
      const loo = g.diagnostics.loo || [];
      const lo = Math.min(...loo.map((p) => Math.min(p.observed, p.predicted - 1.96 * p.sd)));
      const hi = Math.max(...loo.map((p) => Math.max(p.observed, p.predicted + 1.96 * p.sd)));
      const name = g.objective || g.response || g.target;
      const unit = g.target === "score" ? "" : g.output_unit || "";
      await plot(box, [
        { type: "scatter", mode: "lines", name: "exact", x: [lo, hi], y: [lo, hi], line: { color: "#9aa5b1", dash: "dash" }, hoverinfo: "skip" },
        { type: "scatter", mode: "markers", name: "leave-one-out", x: loo.map((p) => p.observed), y: loo.map((p) => p.predicted),
          error_y: { type: "data", array: loo.map((p) => 1.96 * p.sd), color: "#7a8694", thickness: 1 },
          marker: { color: COLORS.ws, size: 8 }, hoverinfo: "text",
          text: loo.map((p) => { const smp = byIndex.get(p.sample_index); return label(`Sample ${p.sample_index}`, [
            ["leave-one-out", [["observed", p.observed, unit], ["predicted", `${num(p.predicted)} ± ${num(1.96 * p.sd)} (95 %)`, unit], ["standardised residual", p.standardised_residual]]],
            ["parameters", smp ? Object.entries(smp.params).map(([k, v]) => [k, v, units()[k]]) : []]]); }) },
      ], baseLayout({ xaxis: { title: { text: `observed ${name} ${unit}` } }, yaxis: { title: { text: `predicted ${name} ${unit}` } }, height: 380, showlegend: false }),
      `job-${id}-loo-${name}`);
      if (sens) await drawSensitivity(sens, g, name);
    }
  };

  const drawSensitivity = async (box, g, name) => {
    const s = g.sensitivity;
    const inputs = s.inputs || g.inputs;
    replace(box, h("h3", null, `Sensitivity of ${name}: Sobol indices`));
    const bars = h("div", { class: "plot-box" });
    box.append(bars);
    await plot(bars, [
      { type: "bar", name: "first order", x: inputs, y: s.first_order, error_y: s.first_order_sd ? { type: "data", array: s.first_order_sd } : undefined, marker: { color: COLORS.ws } },
      { type: "bar", name: "total", x: inputs, y: s.total, error_y: s.total_sd ? { type: "data", array: s.total_sd } : undefined, marker: { color: COLORS.rec } },
    ], baseLayout({ barmode: "group", yaxis: { title: { text: "index (share of variance)" }, rangemode: "tozero" }, height: 340 }), `job-${id}-sobol-${name}`);
    if (s.main_effects && s.main_effects.length) {
      const me = h("div", { class: "plot-box" });
      box.append(h("h3", null, "Main effects (surrogate mean along each parameter, the others averaged out, with its band)"), me);
      const traces = [];
      s.main_effects.forEach((m, i) => {
        const ax = i === 0 ? "" : String(i + 1);
        traces.push({ type: "scatter", mode: "lines", x: m.x, y: m.hi, line: { width: 0 }, hoverinfo: "skip", showlegend: false, xaxis: "x" + ax, yaxis: "y" + ax });
        traces.push({ type: "scatter", mode: "lines", x: m.x, y: m.lo, fill: "tonexty", fillcolor: "rgba(31,78,121,0.18)", line: { width: 0 }, hoverinfo: "skip", showlegend: false, xaxis: "x" + ax, yaxis: "y" + ax });
        traces.push({ type: "scatter", mode: "lines", name: m.input, x: m.x, y: m.mean, line: { color: COLORS.ws }, xaxis: "x" + ax, yaxis: "y" + ax, showlegend: false });
      });
      const n = s.main_effects.length;
      const cols = Math.min(n, 4);
      const layout = baseLayout({ grid: { rows: Math.ceil(n / cols), columns: cols, pattern: "independent" }, height: 240 * Math.ceil(n / cols), showlegend: false });
      s.main_effects.forEach((m, i) => { layout[`xaxis${i === 0 ? "" : i + 1}`] = { title: { text: `${m.input} ${units()[m.input] || ""}` } }; });
      await plot(me, traces, layout, `job-${id}-main-effects-${name}`);
    }
  };

  // --- design ---------------------------------------------------------------------------
  const colourBy = h("select", { id: "design-colour" }, ["handling score", "comfort score", "total at the slider's ratio", "status"].map((x) => h("option", { value: x }, x)));
  const designBox = h("div", { class: "plot-box" });
  const paramPick = h("div", { class: "row small" });
  let picked = null;
  const drawDesign = async () => {
    const s = sections.design;
    const names = st.job.request.parameters.map((p) => p.name);
    if (!picked) picked = new Set(names.slice(0, 6));
    replace(paramPick, "Parameters shown:", names.map((n) => {
      const cb = h("input", { type: "checkbox", id: `pick-${n}`, checked: picked.has(n), on: { change: () => { if (cb.checked) picked.add(n); else picked.delete(n); drawDesign(); } } });
      return h("label", { for: `pick-${n}`, class: "small" }, cb, " ", n);
    }));
    if (!s.contains(designBox)) {
      replace(s, h("h2", null, "Design"), h("p", { class: "muted small" }, "The samples' parameters, pair by pair, coloured by a score."),
        h("div", { class: "row" }, field("Colour by", colourBy)), paramPick, designBox);
    }
    const rows = st.samples ? st.samples.samples : [];
    const show = names.filter((n) => picked.has(n));
    const k = show.length;
    if (k < 2) { replace(designBox, h("p", { class: "muted" }, "Pick at least two parameters.")); return; }
    const wr = st.sel ? st.sel.ratio : { handling: 0.5, comfort: 0.5 };
    const colour = (x) => {
      if (colourBy.value === "status") return x.status === "done" ? (x.feasible === false ? 2 : 1) : x.status === "failed" ? 3 : 0;
      if (!x.scores) return null;
      if (colourBy.value === "handling score") return x.scores.handling;
      if (colourBy.value === "comfort score") return x.scores.comfort;
      return wr.handling * x.scores.handling + wr.comfort * x.scores.comfort;
    };
    const c = rows.map(colour);
    const text = rows.map((x) => label(`Sample ${x.index} · ${x.status}`, [
      ["parameters", Object.entries(x.params).map(([n, v]) => [n, v, units()[n]])],
      ["scores", x.scores ? [["handling", x.scores.handling], ["comfort", x.scores.comfort]] : []],
      ["", x.error ? [["reason", x.error]] : []]]));
    const traces = [];
    const layout = baseLayout({ height: Math.max(420, 170 * k), showlegend: false, margin: { l: 70, r: 90, t: 20, b: 60 } });
    const gap = 0.02;
    const size = (1 - gap * (k - 1)) / k;
    let first = true;
    for (let i = 0; i < k; i++) {
      for (let j = 0; j < k; j++) {
        if (j >= i) continue;
        const idx = i * k + j + 1;
        const ax = idx === 1 ? "" : String(idx);
        traces.push({ type: "scatter", mode: "markers", x: rows.map((x) => x.params[show[j]]), y: rows.map((x) => x.params[show[i]]), xaxis: "x" + ax, yaxis: "y" + ax,
          text, hoverinfo: "text", marker: { size: 6, color: c, colorscale: colourBy.value === "status" ? [[0, "#b0b8c1"], [0.33, "#1d6b3a"], [0.66, "#a4262c"], [1, "#000"]] : "Viridis",
            showscale: first && colourBy.value !== "status", colorbar: { title: { text: colourBy.value }, thickness: 12 } } });
        first = false;
        layout[`xaxis${ax}`] = { domain: [j * (size + gap), j * (size + gap) + size], anchor: "y" + ax, showticklabels: i === k - 1, title: i === k - 1 ? { text: show[j], font: { size: 11 } } : undefined, gridcolor: "#eef1f4" };
        layout[`yaxis${ax}`] = { domain: [1 - (i + 1) * size - i * gap, 1 - i * (size + gap)], anchor: "x" + ax, showticklabels: j === 0, title: j === 0 ? { text: show[i], font: { size: 11 } } : undefined, gridcolor: "#eef1f4" };
      }
    }
    await plot(designBox, traces, layout, `job-${id}-design`);
  };
  colourBy.addEventListener("change", () => drawDesign());

  // --- samples table --------------------------------------------------------------------
  const drawSamples = () => {
    const s = sections.samples;
    const rows = st.samples ? st.samples.samples : [];
    const pnames = st.job.request.parameters.map((p) => p.name);
    const rnames = rows.find((r) => r.responses.length) ? rows.find((r) => r.responses.length).responses.map((r) => [r.name, r.unit]) : [];
    replace(s, h("h2", null, "Samples"),
      h("div", { class: "table-wrap" }, h("table", { id: "samples-table" },
        h("thead", null, h("tr", null, h("th", { class: "num" }, "#"), h("th", null, "Status"),
          pnames.map((n) => h("th", { class: "num" }, n, h("br"), h("span", { class: "muted small" }, units()[n] || ""))),
          rnames.map(([n, u]) => h("th", { class: "num" }, n, h("br"), h("span", { class: "muted small" }, u))),
          h("th", { class: "num" }, "Handling"), h("th", { class: "num" }, "Comfort"), h("th", null, "Note"))),
        h("tbody", null, rows.map((r) => h("tr", null, h("td", { class: "num" }, String(r.index)), h("td", null, badge(r.status)),
          pnames.map((n) => h("td", { class: "num" }, num(r.params[n], 5))),
          rnames.map(([n]) => { const v = r.responses.find((x) => x.name === n); return h("td", { class: "num" }, v ? num(v.value) : "–"); }),
          h("td", { class: "num" }, r.scores ? num(r.scores.handling) : "–"), h("td", { class: "num" }, r.scores ? num(r.scores.comfort) : "–"),
          h("td", { class: "small" }, r.error || "", r.feasible === false ? " infeasible" : "", r.repeats ? ` ${r.repeats} repeats` : "",
            r.warnings && r.warnings.length ? " ⚠ " + r.warnings.map((w) => (typeof w === "string" ? w : w.name || JSON.stringify(w))).join(", ") : "")))))),
      h("div", { class: "row" }, csvButton("samples", `/v1/jobs/${id}/samples?format=csv`, "Download samples CSV")));
  };

  // --- extend ---------------------------------------------------------------------------
  const drawExtend = () => {
    const s = sections.extend;
    const j = st.job;
    const canExtend = j.status === "done" || (external() && j.status === "running");
    if (!canExtend) { replace(s); return; }
    const methodSel = h("select", { id: "extend-method" }, [["space_filling", "space filling (no surrogate needed)"], ["max_variance", "maximum variance"], ["expected_improvement", "expected improvement at a ratio"]]
      .map(([v, t]) => h("option", { value: v }, t)));
    const k = h("input", { type: "number", id: "extend-samples", min: 1, step: 1, value: 4 });
    const ratioIn = h("input", { type: "number", id: "extend-ratio", min: 0, max: 1, step: 0.05, value: st.sel ? st.sel.ratio.handling : 0.5 });
    const ratioField = field("Handling weight of the ratio", ratioIn, "comfort weight = 1 − handling");
    const msg = h("div", { "aria-live": "polite" });
    const sync = () => { ratioField.hidden = methodSel.value !== "expected_improvement"; };
    methodSel.addEventListener("change", sync);
    sync();
    const ikey = idempotencyKey();
    const go2 = h("button", { type: "button", class: "primary", on: { click: async () => {
      const body = { samples: Number(k.value), method: methodSel.value };
      if (methodSel.value === "expected_improvement") body.ratio = `${Number(ratioIn.value)}:${Number((1 - Number(ratioIn.value)).toFixed(10))}`;
      try {
        await api(`/v1/jobs/${id}/extend`, { method: "POST", json: body, headers: { "Idempotency-Key": ikey } });
        replace(msg, h("div", { class: "notice good" }, `Added ${body.samples} samples.`));
        st.results = null;
        st.selH = null;
        selCache.clear();
        refresh(true);
      } catch (e) {
        replace(msg, h("div", { class: "notice bad" }, e.field ? [h("code", null, e.field), " – "] : null, e.detail || String(e)));
      }
    } } }, "Add samples");
    replace(s, h("h2", null, "Extend the study"), h("p", { class: "muted small" }, "Add samples where they help most; the surrogates, recommendations and front are refitted."),
      h("div", { class: "fields" }, field("Method", methodSel), field("Samples to add", k), ratioField), go2, msg);
  };

  // --- refresh loop ---------------------------------------------------------------------
  let busy = false;
  const refresh = async (force) => {
    if (busy || !st.alive) return;
    busy = true;
    try {
      st.job = await api(`/v1/jobs/${id}`);
      const p = st.job.progress;
      const key = `${st.job.status}|${p.samples_done}|${p.samples_failed}|${p.samples_total}|${st.job.updated_at}`;
      drawHead();
      if (force || key !== st.lastKey) {
        st.lastKey = key;
        // The samples, the results and the plotting library load side by side.
        const resultsReady = st.job.status === "done" || (external() && st.job.status === "running" && p.samples_done > 0);
        const [samples] = await Promise.all([api(`/v1/jobs/${id}/samples`), resultsReady ? loadResults() : null, plotly]);
        st.samples = samples;
        if (!resultsReady) { st.results = null; st.resultsWhy = ACTIVE.includes(st.job.status) ? `The job is ${st.job.status}; results appear when it is done.` : `The job is ${st.job.status}.`; }
        await drawFrontSection();
        drawRecs();
        await drawSurrogates();
        await drawDesign();
        drawSamples();
        if (external()) replace(sections.ext, externalPanel(st, { refresh: () => refresh(true), units }));
        drawExtend();
        el.dataset.ready = key;
      }
    } catch (e) {
      replace(notice, h("div", { class: "notice bad" }, e.detail || String(e)));
    } finally {
      busy = false;
    }
    if (st.alive) {
      const again = ACTIVE.includes(st.job.status) ? 1000 : external() && st.job.status === "running" ? 3000 : 0;
      if (again) st.timer = setTimeout(refresh, again);
    }
  };

  const el = h("section", { id: "job-page" }, head, notice, toc, sections.front, sections.recs, sections.surr, sections.design, sections.samples, sections.ext, sections.extend);
  drawHead();
  return {
    el,
    title: `Job ${id}`,
    ready: () => refresh(true),
    dispose: () => { st.alive = false; clearTimeout(st.timer); clearTimeout(selTimer); },
  };
}
