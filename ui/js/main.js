// The router: each URL is a page, drawn from the documented /v1 API.
import { h, replace } from "./dom.js";
import { signOut } from "./api.js";
import * as jobs from "./pages/jobs.js";
import * as models from "./pages/models.js";
import * as newStudy from "./pages/new.js";
import * as job from "./pages/job.js";

const routes = [
  [/^\/$/, (m, q) => jobs.render(q), "/"],
  [/^\/models$/, () => models.renderList(), "/models"],
  [/^\/models\/([^/]+)$/, (m) => models.renderOne(decodeURIComponent(m[1])), "/models"],
  [/^\/new$/, (m, q) => newStudy.render(q), "/new"],
  [/^\/jobs\/(\d+)$/, (m) => job.render(Number(m[1])), "/"],
];

let dispose = null;

async function draw() {
  if (dispose) {
    try { dispose(); } catch (e) { console.warn(e); }
    dispose = null;
  }
  const main = document.getElementById("main");
  const path = location.pathname.replace(/\/+$/, "") || "/";
  const q = new URLSearchParams(location.search);
  for (const a of document.querySelectorAll("header nav a")) a.removeAttribute("aria-current");
  for (const [re, fn, nav] of routes) {
    const m = path.match(re);
    if (!m) continue;
    const link = document.querySelector(`header nav a[href="${nav}"]`);
    if (link) link.setAttribute("aria-current", "page");
    replace(main, h("p", { class: "muted" }, "Loading…"));
    try {
      const page = await fn(m, q);
      replace(main, page.el);
      dispose = page.dispose || null;
      document.title = page.title ? `${page.title} · sprung` : "sprung";
      if (page.ready) page.ready();
    } catch (e) {
      replace(main, h("h1", null, "Something went wrong"), h("p", { class: "error" }, e.detail || e.message || String(e)));
    }
    return;
  }
  replace(main, h("h1", null, "No such page"), h("p", null, "Try the ", h("a", { href: "/", "data-link": "" }, "jobs"), "."));
}

/** Goes to an in-app URL without reloading. */
export function go(url) {
  history.pushState(null, "", url);
  draw();
  window.scrollTo(0, 0);
}
window.sprungGo = go;

document.addEventListener("click", (ev) => {
  const a = ev.target.closest && ev.target.closest("a[data-link]");
  if (!a || ev.defaultPrevented || ev.button !== 0 || ev.metaKey || ev.ctrlKey || ev.shiftKey || ev.altKey) return;
  const url = new URL(a.href, location.href);
  if (url.origin !== location.origin) return;
  ev.preventDefault();
  go(url.pathname + url.search + url.hash);
});
window.addEventListener("popstate", draw);
document.getElementById("signout").addEventListener("click", () => { signOut(); draw(); });
draw();
