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

/** Points that fall on one another become one marker whose label lists them all, so that no
 * point is hidden under another. `pts`: [{x, y, text, ...}]. */
export function merge(pts) {
  const map = new Map();
  for (const p of pts) {
    const k = `${p.x.toPrecision(9)},${p.y.toPrecision(9)}`;
    const m = map.get(k);
    if (m) {
      m.n += 1;
      m.text += "<br>―――<br>" + p.text;
    } else map.set(k, Object.assign({}, p, { n: 1 }));
  }
  return [...map.values()].map((m) => (m.n > 1 ? Object.assign(m, { text: `<b>${m.n} points here</b><br>` + m.text }) : m));
}
