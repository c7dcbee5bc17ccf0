// DOM helpers. Every value from the API becomes a text node or an attribute value, never
// markup: nothing here parses HTML.

/** Makes an element: h("td", {class: "num"}, "1.5"). `on` holds event listeners. */
export function h(tag, attrs, ...children) {
  const el = document.createElement(tag);
  if (attrs) {
    for (const [k, v] of Object.entries(attrs)) {
      if (v === undefined || v === null || v === false) continue;
      if (k === "on") {
        for (const [ev, fn] of Object.entries(v)) el.addEventListener(ev, fn);
      } else if (k === "class") {
        el.className = v;
      } else if (k === "dataset") {
        for (const [dk, dv] of Object.entries(v)) el.dataset[dk] = dv;
      } else if (k === "value") {
        el.value = v;
      } else if (k === "checked" || k === "selected" || k === "disabled" || k === "hidden" || k === "multiple") {
        el[k] = Boolean(v);
      } else {
        el.setAttribute(k, v === true ? "" : String(v));
      }
    }
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children) {
    if (c === undefined || c === null || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else if (c instanceof Node) el.appendChild(c);
    else el.appendChild(document.createTextNode(String(c)));
  }
}

/** Replaces an element's children. */
export function replace(el, ...children) {
  el.replaceChildren();
  append(el, children);
  return el;
}

/** Escapes text for the few places that take markup strings (the plot library's hover
 * labels, which render `<br>` and `<b>` and show entities as characters). */
export function esc(s) {
  return String(s)
    .replaceAll("&", "&amp;")
    .replaceAll("<", "&lt;")
    .replaceAll(">", "&gt;")
    .replaceAll('"', "&quot;")
    .replaceAll("'", "&#39;");
}

/** A labelled input: the label is tied to the control by id. */
let uid = 0;
export function field(label, control, hint) {
  if (!control.id) control.id = "f" + ++uid;
  const err = h("span", { class: "field-error", id: control.id + "-err", role: "alert" });
  control.setAttribute("aria-describedby", err.id);
  return h("div", { class: "field" }, h("label", { for: control.id }, label), control,
    hint ? h("span", { class: "hint" }, hint) : null, err);
}

/** A unique id for controls built without a visible label element. */
export function newId(prefix) {
  return (prefix || "c") + ++uid;
}

/** Triggers a download of a Blob under `filename`. */
export function saveBlob(blob, filename) {
  const url = URL.createObjectURL(blob);
  const a = h("a", { href: url, download: filename, hidden: true });
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

/** A status badge. */
export function badge(status) {
  return h("span", { class: "badge " + String(status).replace(/[^a-z_]/g, "") }, String(status));
}

/** A progress bar with done (green) and failed (red) parts. */
export function progressBar(p, big) {
  const total = Math.max(p.samples_total || 0, 1);
  const done = (100 * (p.samples_done || 0)) / total;
  const failed = (100 * (p.samples_failed || 0)) / total;
  const label = `${p.samples_done} of ${p.samples_total} done, ${p.samples_failed} failed`;
  const bar = h("span", { class: "progress" + (big ? " big" : ""), role: "progressbar", "aria-valuemin": 0,
    "aria-valuemax": p.samples_total, "aria-valuenow": (p.samples_done || 0) + (p.samples_failed || 0), "aria-label": label, title: label });
  const g = h("span", { class: "bar" });
  g.style.width = done + "%";
  const r = h("span", { class: "bar failed" });
  r.style.left = done + "%";
  r.style.width = failed + "%";
  bar.append(g, r);
  return bar;
}
