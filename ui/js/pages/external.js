// The ask/tell tools of an external job: the pending samples to drive next, a CSV upload of
// measured results (file picker or drag and drop), and marking a sample failed.
import { h, replace, saveBlob } from "../dom.js";
import { api, idempotencyKey } from "../api.js";
import { num } from "../format.js";

/** Where a CSV error points: `line[n].name` → "line n, column name". */
export function csvPlace(field) {
  if (!field) return null;
  let m = field.match(/^line\[(\d+)\]\.?(.*)$/);
  if (m) return `line ${m[1]}${m[2] ? `, column ${m[2]}` : ""}`;
  m = field.match(/^header\[(\d+)\]$/);
  if (m) return `header, column ${Number(m[1]) + 1}`;
  return field;
}

export function externalPanel(st, { refresh, units }) {
  const id = st.job.id;
  const declared = (st.job.request.external && st.job.request.external.responses) || [];
  const pending = (st.samples ? st.samples.samples : []).filter((s) => s.status === "pending");
  const pnames = st.job.request.parameters.map((p) => p.name);
  // The message outlives the redraws that the upload itself triggers.
  if (!st.uploadMsg) st.uploadMsg = h("div", { "aria-live": "assertive", id: "upload-result" });
  const msg = st.uploadMsg;

  const template = () => {
    const head = ["sample_index", ...declared.map((r) => `${r.name} [${r.unit}]`)];
    const lines = [head.join(",")];
    for (const s of pending) lines.push([s.index, ...declared.map(() => "")].join(","));
    return lines.join("\n") + "\n";
  };

  const upload = async (text, name) => {
    replace(msg, h("p", { class: "muted" }, `Uploading ${name}…`));
    try {
      const out = await api(`/v1/jobs/${id}/responses`, { method: "POST", body: text, headers: { "Content-Type": "text/csv", "Idempotency-Key": idempotencyKey() } });
      const n = out && out.stored ? out.stored.length : out && out.results ? out.results.length : null;
      replace(msg, h("div", { class: "notice good" }, `Stored ${n === null ? "the" : n} result row${n === 1 ? "" : "s"} of ${name}.`));
      refresh();
    } catch (e) {
      const where = csvPlace(e.field);
      replace(msg, h("div", { class: "notice bad", id: "upload-error" }, h("strong", null, `${name} was not stored`), where ? [": ", h("span", { class: "mono", id: "upload-error-place" }, where)] : null,
        " – ", h("span", { id: "upload-error-detail" }, e.detail || String(e)), h("div", { class: "small" }, "Nothing of this file was stored; fix it and upload it again.")));
    }
  };

  const fileInput = h("input", { type: "file", id: "results-file", accept: ".csv,text/csv", on: { change: async () => {
    const f = fileInput.files[0];
    if (f) await upload(await f.text(), f.name);
    fileInput.value = "";
  } } });
  const drop = h("div", { class: "dropzone", id: "dropzone", tabindex: "0", role: "button", "aria-label": "Drop a results CSV here, or press Enter to choose a file",
    on: {
      dragover: (ev) => { ev.preventDefault(); drop.classList.add("over"); },
      dragleave: () => drop.classList.remove("over"),
      drop: async (ev) => { ev.preventDefault(); drop.classList.remove("over"); const f = ev.dataTransfer.files[0]; if (f) await upload(await f.text(), f.name); },
      keydown: (ev) => { if (ev.key === "Enter" || ev.key === " ") { ev.preventDefault(); fileInput.click(); } },
      click: (ev) => { if (ev.target === drop) fileInput.click(); },
    } }, "Drop a results CSV here, or ", h("label", { for: "results-file" }, "choose a file"), " ", fileInput,
    h("div", { class: "small muted" }, `Header: sample_index, then the responses (${declared.map((r) => `${r.name} [${r.unit}]`).join(", ")}); one row per measurement. The template below has the pending samples' rows to fill in.`));

  const failRow = (s) => {
    const reason = h("input", { type: "text", id: `fail-reason-${s.index}`, placeholder: "reason", "aria-label": `reason sample ${s.index} failed` });
    const btn = h("button", { type: "button", class: "small danger", on: { click: async () => {
      if (!reason.value.trim()) { reason.focus(); reason.setAttribute("aria-invalid", "true"); return; }
      try {
        await api(`/v1/jobs/${id}/samples/${s.index}/fail`, { method: "POST", json: { reason: reason.value.trim() }, headers: { "Idempotency-Key": idempotencyKey() } });
        refresh();
      } catch (e) { replace(msg, h("div", { class: "notice bad" }, e.detail || String(e))); }
    } } }, "Mark failed");
    return h("td", null, reason, " ", btn);
  };

  return h("div", null,
    h("h2", null, "Drive the samples"),
    st.job.awaiting_results ? h("p", null, `${pending.length} sample${pending.length === 1 ? "" : "s"} to run on your rig or simulator, then upload the measured responses.`)
      : h("p", { class: "muted" }, "No sample is waiting for results."),
    pending.length ? [
      h("div", { class: "table-wrap" }, h("table", { id: "pending-table" },
        h("thead", null, h("tr", null, h("th", { class: "num" }, "#"), pnames.map((n) => h("th", { class: "num" }, n, h("br"), h("span", { class: "muted small" }, units()[n] || ""))), h("th", null, "Could not run it?"))),
        h("tbody", null, pending.map((s) => h("tr", null, h("td", { class: "num" }, String(s.index)), pnames.map((n) => h("td", { class: "num" }, num(s.params[n], 6))), failRow(s)))))),
      h("div", { class: "row" }, h("button", { type: "button", class: "small", id: "template", on: { click: () => saveBlob(new Blob([template()], { type: "text/csv" }), `job-${id}-results-template.csv`) } }, "Download a results template (CSV)")),
    ] : null,
    h("h3", null, "Upload results"), drop, msg);
}
