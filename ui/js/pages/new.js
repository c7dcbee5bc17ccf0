// "/new[?model=NAME][&study=STUDY]": the study form. It starts from the model's paper study
// (or its defaults), so submitting it unchanged runs the paper's study; it posts to
// POST /v1/jobs and shows a 422's detail next to the field it names.
import { h, replace, field, newId } from "../dom.js";
import { api, idempotencyKey, Problem } from "../api.js";
import { num } from "../format.js";
import { go } from "../main.js";

const CRITERIA = [["maximin", "maximin (largest smallest distance)"], ["correlation", "correlation (least correlated columns)"],
  ["discrepancy", "discrepancy (centred L2)"], ["random", "random (no optimisation)"], ["centered", "centered (no optimisation)"]];
const SCALES = ["linear", "log", "integer", "levels"];
const KERNELS = [["", "server default"], ["auto", "auto (chosen by cross-validation)"], ["matern52", "Matérn 5/2"], ["matern32", "Matérn 3/2"],
  ["se", "squared exponential"], ["matern52_product", "Matérn 5/2, product form"], ["matern32_product", "Matérn 3/2, product form"]];
const METHODS = [["weighted_sum", "weighted sum (the paper's)"], ["tchebycheff", "augmented Tchebycheff"], ["achievement", "achievement (reference point)"]];
const EXTERNAL = "external";

const clone = (v) => (v === undefined ? undefined : JSON.parse(JSON.stringify(v)));
const numOrUndef = (input) => (input.value.trim() === "" ? undefined : Number(input.value));

function select(options, value, attrs) {
  return h("select", attrs || null, options.map((o) => {
    const [v, label] = Array.isArray(o) ? o : [o, o];
    return h("option", { value: v, selected: String(v) === String(value ?? "") }, label);
  }));
}

function numberInput(value, attrs) {
  return h("input", Object.assign({ type: "number", step: "any", value: value ?? "" }, attrs || {}));
}

/** Registers a control under the API field path it fills, for 422 messages. */
function bind(ctx, path, control) {
  control.dataset.field = path;
  ctx.fields.set(path, control);
  return control;
}

/** A cell holding one control, its hidden label for screen readers and its error line. */
function cell(ctx, path, control, label) {
  if (!control.id) control.id = newId("c");
  control.setAttribute("aria-label", label);
  const err = h("div", { class: "field-error", id: control.id + "-err", role: "alert" });
  control.setAttribute("aria-describedby", err.id);
  bind(ctx, path, control);
  return h("td", null, control, err);
}

export async function render(q) {
  const { models } = await api("/v1/models");
  const names = models.map((m) => m.name);
  const modelName = q.get("model") || (names.includes("ev-cornering") ? "ev-cornering" : names[0]) || EXTERNAL;
  let model = null;
  if (modelName !== EXTERNAL) {
    model = models.find((m) => m.name === modelName) || await api(`/v1/models/${encodeURIComponent(modelName)}`);
  }
  const studies = (model && model.studies) || [];
  const studyName = q.get("study") ?? (studies[0] ? studies[0].name : "");
  const study = studies.find((s) => s.name === studyName);
  const start = study ? clone(study.job) : { model: modelName };
  if (modelName === EXTERNAL && !start.external) {
    start.external = { parameters: [{ name: "spring_rate", unit: "N/m", low: 20000, high: 40000 }], responses: [{ name: "body_accel_rms", unit: "m/s^2" }, { name: "roll_angle_max", unit: "deg" }] };
    start.objectives = { handling: [{ response: "roll_angle_max", weight: 1, sense: "minimize" }], comfort: [{ response: "body_accel_rms", weight: 1, sense: "minimize" }] };
    start.plan = { samples: 12 };
  }

  const ctx = { fields: new Map(), model, start };
  const el = h("form", { id: "study-form", novalidate: true });
  const notice = h("div", { "aria-live": "assertive" });

  const modelSel = select([...names.map((n) => [n, n]), [EXTERNAL, "external (your own rig or simulator: ask/tell)"]], modelName, { id: "model" });
  modelSel.addEventListener("change", () => go(`/new?model=${encodeURIComponent(modelSel.value)}`));
  const studySel = select([...studies.map((s) => [s.name, `${s.name}: ${s.title}`]), ["", "the model's defaults"]], study ? study.name : "", { id: "study" });
  studySel.addEventListener("change", () => go(`/new?model=${encodeURIComponent(modelName)}&study=${encodeURIComponent(studySel.value)}`));

  // Scenario, with its settings; changing it redraws the parts that depend on its responses.
  const scenarios = (model && model.scenarios) || [];
  const scenarioSel = scenarios.length ? select(scenarios.map((s) => [s.name, s.name]), start.scenario || scenarios[0].name, { id: "scenario" }) : null;
  const scenarioBox = h("div");
  const objectivesBox = h("div");
  const constraintsBox = h("div");
  const responsesOf = () => {
    if (!model) return ctx.declaredResponses();
    const s = scenarios.find((x) => x.name === (scenarioSel ? scenarioSel.value : "")) || null;
    return (s ? s.responses : model.responses).map((r) => r.name);
  };
  const scenarioInfo = () => scenarios.find((x) => x.name === (scenarioSel ? scenarioSel.value : "")) || null;

  const drawScenario = (settingsStart) => {
    const s = scenarioInfo();
    ctx.settings = [];
    if (!s) { replace(scenarioBox); return; }
    replace(scenarioBox, h("p", { class: "muted small" }, s.description || ""),
      h("div", { class: "fields" }, s.settings.map((st) => {
        const given = settingsStart ? settingsStart[st.name] : undefined;
        let control;
        if (st.kind === "number") {
          control = numberInput(given ?? st.default, { min: st.min_allowed, max: st.max_allowed });
        } else if (st.kind === "choice") {
          control = select(st.options, given ?? st.default);
        } else {
          const curve = given || st.default;
          control = h("textarea", { rows: 4 });
          control.value = curve.x.map((x, i) => `${x}, ${curve.y[i]}`).join("\n");
        }
        bind(ctx, `scenario_settings.${st.name}`, control);
        ctx.settings.push({ st, control, given: given !== undefined });
        const hint = st.kind === "number" ? `${st.unit || ""} · allowed ${num(st.min_allowed)} … ${num(st.max_allowed)}`
          : st.kind === "choice" ? st.options.join(", ")
          : `one "${st.x.name} [${st.x.unit}], ${st.y.name} [${st.y.unit}]" pair per line, at most ${st.max_points}`;
        return field(st.name, control, `${hint}. ${st.description || ""}`);
      })));
  };
  drawScenario(start.scenario_settings);
  if (scenarioSel) scenarioSel.addEventListener("change", () => {
    drawScenario(undefined);
    drawObjectives(null);
    drawConstraints([]);
  });

  // Parameters: every model parameter varied (bounds, scale, levels) or fixed.
  const paramRows = [];
  let paramsBox;
  if (model) {
    const listed = start.parameters;
    const tbody = h("tbody");
    for (const p of model.parameters) {
      const given = listed ? listed.find((x) => x.name === p.name) : undefined;
      const varied = listed ? Boolean(given) && given.value === undefined : true;
      const mode = select([["vary", "vary"], ["fixed", "fixed"]], varied ? "vary" : "fixed", { "aria-label": `${p.name}: vary or fix` });
      const low = numberInput(given && given.low !== undefined ? given.low : p.default_low, { "aria-label": `${p.name} low` });
      const high = numberInput(given && given.high !== undefined ? given.high : p.default_high, { "aria-label": `${p.name} high` });
      const scale = select(SCALES, (given && given.scale) || (given && given.levels ? "levels" : p.scale || "linear"), { "aria-label": `${p.name} scale` });
      const levels = h("input", { type: "text", class: "narrow", value: given && given.levels ? given.levels.join(", ") : "", placeholder: "e.g. 1, 2, 4", "aria-label": `${p.name} levels` });
      const value = numberInput(given && given.value !== undefined ? given.value : p.nominal, { "aria-label": `${p.name} fixed value` });
      const row = { p, given, mode, low, high, scale, levels, value, errs: {} };
      const errCell = (c, key) => { const e = h("div", { class: "field-error", role: "alert", id: newId("e") }); c.setAttribute("aria-describedby", e.id); row.errs[key] = e; return h("td", null, c, e); };
      const tr = h("tr", null,
        h("td", null, h("span", { class: "mono" }, p.name), h("div", { class: "small muted" }, `${p.unit} · allowed ${num(p.min_allowed)} … ${num(p.max_allowed)}`)),
        errCell(mode, "mode"), errCell(low, "low"), errCell(high, "high"), errCell(scale, "scale"), errCell(levels, "levels"), errCell(value, "value"));
      const sync = () => {
        const v = mode.value === "vary";
        for (const c of [low, high, scale]) c.disabled = !v;
        levels.disabled = !v || scale.value !== "levels";
        value.disabled = v;
      };
      mode.addEventListener("change", sync);
      scale.addEventListener("change", sync);
      sync();
      paramRows.push(row);
      tbody.append(tr);
    }
    paramsBox = h("div", { class: "table-wrap" }, h("table", { id: "parameters" },
      h("thead", null, h("tr", null, h("th", null, "Parameter"), h("th", null, "Use"), h("th", null, "Low"), h("th", null, "High"),
        h("th", null, "Scale"), h("th", null, "Levels"), h("th", null, "Fixed value"))), tbody));
  } else {
    paramsBox = declarationTable(ctx, "external.parameters", start.external.parameters, true);
  }
  let responsesBox = null;
  if (!model) {
    responsesBox = declarationTable(ctx, "external.responses", start.external.responses, false);
    ctx.declaredResponses = () => responsesBox.rows().map((r) => r.name.value.trim()).filter(Boolean);
  }

  // Vehicle data (built-in models): overrides of the defaults.
  const vehicleInputs = [];
  const vehicleBox = model && model.vehicle && model.vehicle.length ? h("details", null,
    h("summary", null, `Vehicle data (${model.vehicle.length} values; defaults from the paper)`),
    h("div", { class: "fields" }, model.vehicle.map((v) => {
      const given = start.vehicle ? start.vehicle[v.name] : undefined;
      const input = numberInput(given ?? v.default, { min: v.min_allowed, max: v.max_allowed });
      bind(ctx, `vehicle.${v.name}`, input);
      vehicleInputs.push({ v, input, given: given !== undefined });
      return field(v.name, input, `${v.unit} · default ${num(v.default)} · allowed ${num(v.min_allowed)} … ${num(v.max_allowed)}`);
    }))) : null;

  // Plan.
  const plan = start.plan || {};
  const samples = bind(ctx, "plan.samples", numberInput(plan.samples ?? 20, { min: 1, step: 1 }));
  const criterion = bind(ctx, "plan.criterion", select(CRITERIA, plan.criterion || "maximin"));
  const iterations = bind(ctx, "plan.iterations", numberInput(plan.iterations ?? "", { min: 0, step: 1, placeholder: "10000" }));
  const seed = bind(ctx, "plan.seed", numberInput(plan.seed ?? "", { min: 0, step: 1, placeholder: "drawn by the server" }));

  // Objectives.
  const drawObjectives = (o) => {
    const s = scenarioInfo();
    const obj = o || (s ? s.default_objectives : model ? model.default_objectives : null) || { handling: [], comfort: [] };
    ctx.terms = {};
    replace(objectivesBox, ["handling", "comfort"].map((part) => {
      const tbody = h("tbody");
      ctx.terms[part] = [];
      const addRow = (t) => {
        const resp = h("select", null, responsesOf().map((r) => h("option", { value: r, selected: r === t.response }, r)));
        if (!responsesOf().includes(t.response) && t.response) resp.append(h("option", { value: t.response, selected: true }, t.response));
        const weight = numberInput(t.weight, { min: 0, class: "narrow" });
        const sense = select(["minimize", "maximize"], t.sense);
        const entry = { resp, weight, sense, tr: null };
        const rm = h("button", { type: "button", class: "small", on: { click: () => { entry.tr.remove(); ctx.terms[part] = ctx.terms[part].filter((x) => x !== entry); } } }, "Remove");
        entry.tr = h("tr", null, h("td", null, resp), h("td", null, weight), h("td", null, sense), h("td", null, rm));
        resp.setAttribute("aria-label", `${part} term response`);
        weight.setAttribute("aria-label", `${part} term weight`);
        sense.setAttribute("aria-label", `${part} term sense`);
        ctx.terms[part].push(entry);
        tbody.append(entry.tr);
      };
      for (const t of obj[part] || []) addRow(t);
      const err = h("div", { class: "field-error", role: "alert" });
      ctx.termErr = ctx.termErr || {};
      ctx.termErr[part] = err;
      return h("div", { class: "panel" }, h("h3", null, part === "handling" ? "Handling score" : "Comfort score"),
        h("table", null, h("thead", null, h("tr", null, h("th", null, "Response"), h("th", null, "Weight"), h("th", null, "Sense"), h("th", null, ""))), tbody), err,
        h("button", { type: "button", class: "small", on: { click: () => addRow({ response: responsesOf()[0], weight: 1, sense: "minimize" }) } }, `Add a ${part} term`));
    }));
  };
  drawObjectives(start.objectives || null);

  // Ratios.
  const ratioBody = h("tbody");
  ctx.ratios = [];
  const addRatio = (r) => {
    const hd = numberInput(r.handling, { min: 0, max: 1, class: "narrow", "aria-label": "ratio handling weight" });
    const cf = numberInput(r.comfort, { min: 0, max: 1, class: "narrow", "aria-label": "ratio comfort weight" });
    hd.addEventListener("input", () => { if (hd.value !== "") cf.value = String(Number((1 - Number(hd.value)).toFixed(10))); });
    const entry = { hd, cf, errs: h("div", { class: "field-error", role: "alert" }) };
    const rm = h("button", { type: "button", class: "small", on: { click: () => { entry.tr.remove(); ctx.ratios = ctx.ratios.filter((x) => x !== entry); } } }, "Remove");
    entry.tr = h("tr", null, h("td", null, hd), h("td", null, cf), h("td", null, rm, entry.errs));
    ctx.ratios.push(entry);
    ratioBody.append(entry.tr);
  };
  const defaultRatios = (model && model.default_ratios) || [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9].map((x) => ({ handling: x, comfort: Number((1 - x).toFixed(10)) }));
  for (const r of start.ratios || defaultRatios) addRatio(r);
  const ratioErr = h("div", { class: "field-error", role: "alert" });
  bind(ctx, "ratios", ratioErr);

  // Constraints.
  const drawConstraints = (list) => {
    ctx.constraints = [];
    const tbody = h("tbody");
    const addRow = (c) => {
      const resp = h("select", { "aria-label": "constrained response" }, responsesOf().map((r) => h("option", { value: r, selected: r === c.response }, r)));
      const min = numberInput(c.min, { class: "narrow", "aria-label": "constraint minimum" });
      const max = numberInput(c.max, { class: "narrow", "aria-label": "constraint maximum" });
      const conf = numberInput(c.confidence, { class: "narrow", min: 0.5, max: 0.999, placeholder: "0.5", "aria-label": "constraint confidence" });
      const entry = { resp, min, max, conf };
      const rm = h("button", { type: "button", class: "small", on: { click: () => { entry.tr.remove(); ctx.constraints = ctx.constraints.filter((x) => x !== entry); } } }, "Remove");
      entry.tr = h("tr", null, h("td", null, resp), h("td", null, min), h("td", null, max), h("td", null, conf), h("td", null, rm));
      ctx.constraints.push(entry);
      tbody.append(entry.tr);
    };
    for (const c of list) addRow(c);
    replace(constraintsBox, h("table", null, h("thead", null, h("tr", null, h("th", null, "Response"), h("th", null, "At least"), h("th", null, "At most"),
      h("th", null, "Confidence"), h("th", null, ""))), tbody),
      h("button", { type: "button", class: "small", on: { click: () => addRow({ response: responsesOf()[0] }) } }, "Add a constraint"),
      h("p", { class: "hint small muted" }, "Bounds in the response's unit. Recommendations meet them on the surrogate mean (confidence 0.5) or with the given posterior probability."));
  };
  drawConstraints(start.constraints || []);

  // Surrogate and method.
  const sur = start.surrogate || {};
  const kernel = bind(ctx, "surrogate.kernel", select(KERNELS, sur.kernel || ""));
  const starts = bind(ctx, "surrogate.starts", numberInput(sur.starts ?? "", { min: 1, step: 1, placeholder: "8" }));
  const mode = bind(ctx, "surrogate.mode", select([["", "server default (per score)"], ["per_score", "per score (the paper's)"], ["per_response", "per response"]], sur.mode || ""));
  const noise = bind(ctx, "surrogate.noise", select([["", "server default"], ["fixed", "fixed (interpolate)"], ["estimated", "estimated (noisy data)"]], sur.noise || ""));
  const mean = bind(ctx, "surrogate.mean", select([["", "server default (constant)"], ["constant", "constant"], ["linear", "linear"]], sur.mean || ""));
  const method = bind(ctx, "recommendation_method", select(METHODS, start.recommendation_method || "weighted_sum"));
  const refH = bind(ctx, "reference_point.handling", numberInput(start.reference_point ? start.reference_point.handling : "", { class: "narrow" }));
  const refC = bind(ctx, "reference_point.comfort", numberInput(start.reference_point ? start.reference_point.comfort : "", { class: "narrow" }));
  const refBox = h("div", { class: "fields" }, field("Reference handling score", refH), field("Reference comfort score", refC));
  const syncRef = () => { refBox.hidden = method.value !== "achievement"; };
  method.addEventListener("change", syncRef);
  syncRef();

  /** The request body the form describes. */
  const collect = () => {
    const body = { model: modelName };
    if (scenarioSel) body.scenario = scenarioSel.value;
    if (ctx.settings && ctx.settings.length) {
      const ss = {};
      for (const { st, control } of ctx.settings) {
        if (st.kind === "number") ss[st.name] = control.value.trim() === "" ? control.value : Number(control.value);
        else if (st.kind === "choice") ss[st.name] = control.value;
        else {
          const x = [], y = [];
          for (const line of control.value.split("\n").map((l) => l.trim()).filter(Boolean)) {
            const [a, b] = line.split(/[,;\s]+/);
            x.push(Number(a)); y.push(Number(b));
          }
          ss[st.name] = { x, y };
        }
      }
      body.scenario_settings = ss;
    }
    ctx.paramIndex = [];
    if (model) {
      const allDefault = !start.parameters && paramRows.every((r) => r.mode.value === "vary" && Number(r.low.value) === r.p.default_low
        && Number(r.high.value) === r.p.default_high && r.scale.value === (r.p.scale || "linear"));
      if (!allDefault) {
        body.parameters = [];
        for (const r of paramRows) {
          if (r.mode.value === "vary") {
            const e = { name: r.p.name, low: numOrUndef(r.low), high: numOrUndef(r.high) };
            if (r.scale.value !== "linear" || (r.given && r.given.scale)) e.scale = r.scale.value;
            if (r.scale.value === "levels") e.levels = r.levels.value.split(/[,;\s]+/).filter(Boolean).map(Number);
            body.parameters.push(e);
            ctx.paramIndex.push(r);
          } else if (Number(r.value.value) !== r.p.nominal || (r.given && r.given.value !== undefined)) {
            body.parameters.push({ name: r.p.name, value: numOrUndef(r.value) });
            ctx.paramIndex.push(r);
          }
        }
      }
      if (vehicleInputs.length) {
        const v = {};
        for (const x of vehicleInputs) {
          const val = numOrUndef(x.input);
          if (x.given || (val !== undefined && val !== x.v.default)) v[x.v.name] = val;
        }
        if (Object.keys(v).length) body.vehicle = v;
      }
    } else {
      body.external = { parameters: paramsBox.collect(), responses: responsesBox.collect() };
    }
    body.plan = { samples: numOrUndef(samples), criterion: criterion.value };
    if (iterations.value.trim() !== "") body.plan.iterations = Number(iterations.value);
    if (seed.value.trim() !== "") body.plan.seed = Number(seed.value);
    const terms = (part) => ctx.terms[part].map((t) => ({ response: t.resp.value, weight: numOrUndef(t.weight), sense: t.sense.value }));
    body.objectives = { handling: terms("handling"), comfort: terms("comfort") };
    body.ratios = ctx.ratios.map((r) => ({ handling: numOrUndef(r.hd), comfort: numOrUndef(r.cf) }));
    const cs = ctx.constraints.map((c) => {
      const e = { response: c.resp.value };
      if (c.min.value.trim() !== "") e.min = Number(c.min.value);
      if (c.max.value.trim() !== "") e.max = Number(c.max.value);
      if (c.conf.value.trim() !== "") e.confidence = Number(c.conf.value);
      return e;
    });
    if (cs.length) body.constraints = cs;
    const s = {};
    if (kernel.value) s.kernel = kernel.value;
    if (starts.value.trim() !== "") s.starts = Number(starts.value);
    if (mode.value) s.mode = mode.value;
    if (noise.value) s.noise = noise.value;
    if (mean.value) s.mean = mean.value;
    if (Object.keys(s).length) body.surrogate = s;
    if (method.value !== "weighted_sum" || start.recommendation_method) body.recommendation_method = method.value;
    if (method.value === "achievement" && (refH.value.trim() !== "" || refC.value.trim() !== "")) {
      body.reference_point = { handling: numOrUndef(refH), comfort: numOrUndef(refC) };
    }
    return body;
  };

  /** The control a 422's field names, or the nearest one by prefix. */
  const controlFor = (path) => {
    if (!path) return null;
    let m = path.match(/^parameters\[(\d+)\]\.?(\w*)/);
    if (m && ctx.paramIndex[Number(m[1])]) {
      const r = ctx.paramIndex[Number(m[1])];
      const key = m[2] || (r.mode.value === "vary" ? "low" : "value");
      return { control: r[key] || r.low, err: r.errs[key] || r.errs.low };
    }
    m = path.match(/^objectives\.(handling|comfort)\[(\d+)\]\.?(\w*)/);
    if (m && ctx.terms[m[1]][Number(m[2])]) {
      const t = ctx.terms[m[1]][Number(m[2])];
      const c = { response: t.resp, weight: t.weight, sense: t.sense }[m[3]] || t.resp;
      return { control: c, err: ctx.termErr[m[1]] };
    }
    m = path.match(/^objectives\.?(handling|comfort)?/);
    if (m && m[0]) return { control: null, err: ctx.termErr[m[1] || "handling"] };
    m = path.match(/^ratios\[(\d+)\]\.?(\w*)/);
    if (m && ctx.ratios[Number(m[1])]) {
      const r = ctx.ratios[Number(m[1])];
      return { control: m[2] === "comfort" ? r.cf : r.hd, err: r.errs };
    }
    m = path.match(/^constraints\[(\d+)\]\.?(\w*)/);
    if (m && ctx.constraints[Number(m[1])]) {
      const c = ctx.constraints[Number(m[1])];
      const ctl = { response: c.resp, min: c.min, max: c.max, confidence: c.conf }[m[2]] || c.resp;
      return { control: ctl, err: constraintsErr };
    }
    for (let p = path; p; p = p.replace(/(\.[^.[]*|\[\d+\])$/, "")) {
      const c = ctx.fields.get(p);
      if (c) return { control: c, err: document.getElementById(c.id + "-err") || c.parentElement.querySelector(".field-error") };
      if (!/[.[]/.test(p)) break;
    }
    const ext = path.match(/^external\.(parameters|responses)/);
    if (ext) return (ext[1] === "parameters" ? paramsBox : responsesBox).controlFor(path);
    return null;
  };
  const constraintsErr = h("div", { class: "field-error", role: "alert" });

  const clearErrors = () => {
    for (const e of el.querySelectorAll(".field-error")) e.textContent = "";
    for (const c of el.querySelectorAll("[aria-invalid]")) c.removeAttribute("aria-invalid");
    replace(notice);
  };

  const submit = h("button", { type: "submit", class: "primary", id: "submit" }, "Start the study");
  const preview = h("pre", { class: "json", hidden: true, id: "preview" });
  const previewBtn = h("button", { type: "button", on: { click: () => {
    preview.hidden = !preview.hidden;
    preview.textContent = JSON.stringify(collect(), null, 2);
  } } }, "Show the request");
  const key = idempotencyKey();

  el.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    clearErrors();
    submit.disabled = true;
    try {
      const body = collect();
      preview.textContent = JSON.stringify(body, null, 2);
      const job = await api("/v1/jobs", { method: "POST", json: body, headers: { "Idempotency-Key": key } });
      go(`/jobs/${job.id}`);
    } catch (e) {
      submit.disabled = false;
      if (!(e instanceof Problem)) throw e;
      const target = controlFor(e.field);
      replace(notice, h("div", { class: "notice bad", id: "form-error" },
        h("strong", null, `${e.status} ${e.title || ""}`.trim()), ": ", e.field ? h("code", null, e.field) : null, e.field ? " – " : null, e.detail));
      if (target) {
        if (target.err) target.err.textContent = e.detail;
        if (target.control) {
          target.control.setAttribute("aria-invalid", "true");
          const details = target.control.closest("details");
          if (details) details.open = true;
          target.control.focus();
        }
      } else {
        notice.scrollIntoView({ block: "center" });
      }
    }
  });

  replace(el,
    h("h1", null, "New study"),
    h("p", { class: "muted" }, study ? `Starting from ${study.name}: ${study.title}. Submitting it unchanged runs the paper's study.`
      : model ? "Starting from the model's defaults." : "An external job: sprung plans the samples and you post the measured responses."),
    notice,
    h("fieldset", null, h("legend", null, "Model"),
      h("div", { class: "fields" }, field("Model", modelSel), model ? field("Start from", studySel) : null, scenarioSel ? field("Scenario", scenarioSel) : null),
      scenarioBox),
    h("fieldset", null, h("legend", null, model ? "Parameters" : "Parameters you set"), paramsBox, vehicleBox),
    responsesBox ? h("fieldset", null, h("legend", null, "Responses you measure"), responsesBox) : null,
    h("fieldset", null, h("legend", null, "Plan (Latin hypercube)"),
      h("div", { class: "fields" }, field("Samples", samples), field("Criterion", criterion), field("Iterations", iterations, "candidate exchanges of the optimiser"),
        field("Seed", seed, "same seed, same plan"))),
    h("fieldset", null, h("legend", null, "Objectives"), objectivesBox),
    h("fieldset", null, h("legend", null, "Ratios (handling : comfort weights of the recommendations)"),
      h("table", null, h("thead", null, h("tr", null, h("th", null, "Handling"), h("th", null, "Comfort"), h("th", null, ""))), ratioBody), ratioErr,
      h("button", { type: "button", class: "small", on: { click: () => addRatio({ handling: 0.5, comfort: 0.5 }) } }, "Add a ratio")),
    h("fieldset", null, h("legend", null, "Constraints on responses"), constraintsBox, constraintsErr),
    h("fieldset", null, h("legend", null, "Surrogates and recommendations"),
      h("div", { class: "fields" }, field("Kernel", kernel), field("Optimiser starts", starts), field("Mode", mode), field("Noise", noise), field("Mean", mean),
        field("Recommendation method", method)), refBox),
    h("div", { class: "row" }, submit, previewBtn, h("a", { href: "/", "data-link": "" }, "Cancel")),
    preview);
  return { el, title: "New study" };
}

/** The declaration table of an external job's parameters or responses. */
function declarationTable(ctx, prefix, list, isParams) {
  const tbody = h("tbody");
  const rows = [];
  const add = (d) => {
    const name = h("input", { type: "text", value: d.name || "", "aria-label": "name" });
    const unit = h("input", { type: "text", class: "narrow", value: d.unit || "", "aria-label": "unit" });
    const r = { name, unit, errs: h("div", { class: "field-error", role: "alert" }) };
    const cells = [h("td", null, name), h("td", null, unit)];
    if (isParams) {
      r.low = numberInput(d.low, { class: "narrow", "aria-label": "low" });
      r.high = numberInput(d.high, { class: "narrow", "aria-label": "high" });
      r.scale = select(SCALES, d.scale || "linear", { "aria-label": "scale" });
      r.levels = h("input", { type: "text", class: "narrow", value: d.levels ? d.levels.join(", ") : "", "aria-label": "levels" });
      cells.push(h("td", null, r.low), h("td", null, r.high), h("td", null, r.scale), h("td", null, r.levels));
    }
    const rm = h("button", { type: "button", class: "small", on: { click: () => { r.tr.remove(); rows.splice(rows.indexOf(r), 1); } } }, "Remove");
    cells.push(h("td", null, rm, r.errs));
    r.tr = h("tr", null, cells);
    rows.push(r);
    tbody.append(r.tr);
  };
  for (const d of list) add(d);
  const heads = isParams ? ["Name", "Unit", "Low", "High", "Scale", "Levels", ""] : ["Name", "Unit", ""];
  const box = h("div", null, h("table", { id: prefix.replace(".", "-") }, h("thead", null, h("tr", null, heads.map((x) => h("th", null, x)))), tbody),
    h("button", { type: "button", class: "small", on: { click: () => add({}) } }, isParams ? "Add a parameter" : "Add a response"));
  box.rows = () => rows;
  box.collect = () => rows.map((r) => {
    const e = { name: r.name.value.trim(), unit: r.unit.value.trim() };
    if (isParams) {
      if (r.low.value.trim() !== "") e.low = Number(r.low.value);
      if (r.high.value.trim() !== "") e.high = Number(r.high.value);
      if (r.scale.value !== "linear") e.scale = r.scale.value;
      if (r.scale.value === "levels") e.levels = r.levels.value.split(/[,;\s]+/).filter(Boolean).map(Number);
    }
    return e;
  });
  box.controlFor = (path) => {
    const m = path.match(/\[(\d+)\]\.?(\w*)/);
    const r = m && rows[Number(m[1])];
    if (!r) return { control: null, err: rows[0] ? rows[0].errs : null };
    return { control: r[m[2]] || r.name, err: r.errs };
  };
  return box;
}
