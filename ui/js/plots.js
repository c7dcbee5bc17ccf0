// The plots of a job page, drawn with the vendored plotly.js (basic bundle), loaded on first
// use. Hover labels are built here from API values escaped as text.
import { h, esc } from "./dom.js";
import { num } from "./format.js";

let loading = null;

/** Loads the plotting library once (a script of this server: CSP script-src 'self'). */
export function loadPlotly() {
  if (window.Plotly) return Promise.resolve(window.Plotly);
  if (!loading) {
    const base = document.getElementById("main").dataset.assetBase;
    loading = new Promise((resolve, reject) => {
      const s = document.createElement("script");
      s.src = `${base}/vendor/plotly-basic.min.js`;
      s.onload = () => resolve(window.Plotly);
      s.onerror = () => reject(new Error("the plotting library did not load"));
      document.head.appendChild(s);
    });
  }
  return loading;
}

const FONT = { family: "system-ui, -apple-system, Segoe UI, Roboto, Arial, sans-serif", size: 13, color: "#1b1f24" };

export function baseLayout(extra) {
  return Object.assign({
    font: FONT,
    margin: { l: 64, r: 20, t: 30, b: 56 },
    hovermode: "closest",
    hoverdistance: 30,
    hoverlabel: { align: "left", bgcolor: "#ffffff", bordercolor: "#1f4e79", font: { family: FONT.family, size: 12, color: "#1b1f24" } },
    legend: { orientation: "h", y: -0.18 },
    paper_bgcolor: "#ffffff",
    plot_bgcolor: "#ffffff",
  }, extra || {});
}

export const CONFIG = { responsive: true, displaylogo: false, modeBarButtonsToRemove: ["select2d", "lasso2d", "toImage"] };

/** Draws (or redraws) a plot; the container gets SVG and PNG download buttons once. */
export async function plot(container, traces, layout, filename) {
  const Plotly = await loadPlotly();
  const gd = container.querySelector(".plot") || container.appendChild(h("div", { class: "plot" }));
  await Plotly.react(gd, traces, layout, CONFIG);
  if (!container.querySelector(".plot-tools")) {
    const save = (format) => Plotly.downloadImage(gd, { format, filename, width: gd.clientWidth || 900, height: gd.clientHeight || 500 });
    container.appendChild(h("div", { class: "plot-tools" },
      h("button", { type: "button", class: "small", on: { click: () => save("svg") } }, "Download SVG"),
      h("button", { type: "button", class: "small", on: { click: () => save("png") } }, "Download PNG")));
  }
  return gd;
}

/** Lines of a hover label: a bold title, then `name = value unit` lines, all escaped. */
export function label(title, sections) {
  const out = [`<b>${esc(title)}</b>`];
  for (const [head, lines] of sections) {
    if (!lines || !lines.length) continue;
    if (head) out.push(`<i>${esc(head)}</i>`);
    for (const [k, v, unit] of lines) out.push(`${esc(k)} = ${esc(typeof v === "number" ? num(v) : v ?? "–")}${unit && unit !== "1" ? " " + esc(unit) : ""}`);
  }
  return out.join("<br>");
}

/** Points that fall on one another, or within 1 % of the data's ranges (about 5 pixels: the
 * library treats every marker within 3 pixels of the pointer as hit, first come first
 * served), are grouped (transitively); every point keeps its own marker, but its label
 * lists the whole group, so that no point is hidden under another whichever marker the
 * pointer finds. `pts`: [{x, y, text}]. */
export function merge(pts) {
  const xs = pts.map((p) => p.x);
  const ys = pts.map((p) => p.y);
  const sx = (Math.max(...xs) - Math.min(...xs)) || 1;
  const sy = (Math.max(...ys) - Math.min(...ys)) || 1;
  const tol = 1 / 100;
  const parent = pts.map((_, i) => i);
  const root = (i) => (parent[i] === i ? i : (parent[i] = root(parent[i])));
  for (let i = 0; i < pts.length; i++) {
    for (let j = i + 1; j < pts.length; j++) {
      if (Math.abs(pts[i].x - pts[j].x) / sx <= tol && Math.abs(pts[i].y - pts[j].y) / sy <= tol) parent[root(j)] = root(i);
    }
  }
  // Within a group, points with the same details (the same setting and scores, e.g. a
  // predicted front point that several ratios reach) are listed once under all their titles.
  const groups = new Map();
  pts.forEach((p, i) => {
    const r = root(i);
    if (!groups.has(r)) groups.set(r, { n: 0, bodies: new Map() });
    const g = groups.get(r);
    const cut = p.text.indexOf("<br>");
    const title = cut < 0 ? p.text : p.text.slice(0, cut);
    const body = cut < 0 ? "" : p.text.slice(cut + 4);
    g.n += 1;
    if (!g.bodies.has(body)) g.bodies.set(body, []);
    g.bodies.get(body).push(title);
  });
  const texts = new Map();
  for (const [r, g] of groups) {
    const parts = [...g.bodies].map(([body, titles]) => {
      const shown = titles.length > 6 ? [...titles.slice(0, 5), `… and ${titles.length - 5} more with the same setting`] : titles;
      return shown.join("<br>") + (body ? "<br>" + body : "");
    });
    const full = (g.n > 1 ? `<b>${g.n} points here</b><br>` : "") + parts.join("<br>―――<br>");
    // A label taller than the plot would not show: the tooltip keeps the first part, the
    // details panel beside the plot shows everything.
    const short = parts.length > 1 && full.split("<br>").length > 24
      ? `<b>${g.n} points here</b><br>` + parts[0] + `<br>―――<br><i>${parts.length - 1} more setting(s) here: see the point details</i>`
      : full;
    texts.set(r, { full, short });
  }
  return pts.map((p, i) => ({ x: p.x, y: p.y, text: texts.get(root(i)).short, full: texts.get(root(i)).full }));
}

const ENTITIES = { "&amp;": "&", "&lt;": "<", "&gt;": ">", "&quot;": '"', "&#39;": "'" };

/** A label's markup (only <br>, <b>, <i> and the entities `esc` writes) as text lines. */
export function labelLines(markup) {
  return markup.split("<br>").map((line) => ({
    bold: line.startsWith("<b>"),
    italic: line.startsWith("<i>"),
    text: line.replace(/<\/?[bi]>/g, "").replace(/&(amp|lt|gt|quot|#39);/g, (m) => ENTITIES[m]),
  }));
}
