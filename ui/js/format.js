// Number and date formatting for tables and hover labels.

/** Four significant digits, without exponent for ordinary magnitudes. */
export function num(v, digits = 4) {
  if (v === null || v === undefined || v === "") return "–";
  if (typeof v !== "number") return String(v);
  if (!Number.isFinite(v)) return String(v);
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e6 || a < 1e-3) return v.toExponential(digits - 1);
  return Number(v.toPrecision(digits)).toLocaleString("en-US", { maximumFractionDigits: 12 });
}

/** A value with its unit. */
export function withUnit(v, unit) {
  return unit && unit !== "1" ? `${num(v)} ${unit}` : num(v);
}

/** Percent with one decimal. */
export function pct(v) {
  return v === null || v === undefined ? "–" : `${v >= 0 ? "+" : ""}${v.toFixed(1)} %`;
}

/** "2026-12-17 03:12:40" from an RFC 3339 time, in the browser's zone. */
export function when(t) {
  if (!t) return "–";
  const d = new Date(t);
  if (Number.isNaN(d.getTime())) return String(t);
  const p = (n) => String(n).padStart(2, "0");
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}:${p(d.getSeconds())}`;
}

/** "handling 0.3 : comfort 0.7". */
export function ratio(r) {
  return `handling ${num(r.handling, 3)} : comfort ${num(r.comfort, 3)}`;
}
