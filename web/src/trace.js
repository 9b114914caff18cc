// A trace CSV (the CLI's `<scenario>-<controller>.csv`, the page's own runs,
// or a file the user opens) as columns of numbers.

/** The columns a trace must have to be animated. */
export const REQUIRED = ["t", "x", "y", "theta", "x_ref", "y_ref", "theta_ref", "e1", "e2", "e3", "tau1", "tau2", "tau3", "tau4"];

/**
 * Parses trace CSV text: `{ columns, data: {name: Float64Array}, rows }`.
 * Throws an Error naming the line of a bad cell or the missing columns.
 */
export function parseTrace(text, name = "trace") {
  const lines = text.split(/\r?\n/);
  const header = (lines[0] || "").split(",").map((s) => s.trim());
  const missing = REQUIRED.filter((c) => !header.includes(c));
  if (missing.length) {
    throw new Error(`${name}: not a mecanum trace: no column ${missing.join(", ")} (a trace CSV of \`mecanum run\`, \`compare\` or the page)`);
  }
  let rows = lines.length - 1;
  while (rows > 0 && lines[rows].trim() === "") rows--;
  const data = {};
  for (const c of header) data[c] = new Float64Array(rows);
  for (let i = 0; i < rows; i++) {
    const cells = lines[i + 1].split(",");
    if (cells.length !== header.length) {
      throw new Error(`${name}:${i + 2}: ${cells.length} cells, the header has ${header.length}`);
    }
    for (let j = 0; j < header.length; j++) {
      const v = Number(cells[j]);
      if (Number.isNaN(v) && cells[j].trim() !== "NaN") {
        throw new Error(`${name}:${i + 2}: column ${header[j]}: ${JSON.stringify(cells[j].slice(0, 40))} is not a number`);
      }
      data[header[j]][i] = v;
    }
  }
  if (rows === 0) throw new Error(`${name}: the trace has no rows`);
  return { columns: header, data, rows };
}

/** The controller a trace file's name says it ran (`nominal-fxafc-g.csv`), if any. */
export function controllerOfFile(fileName, registry) {
  const stem = fileName.replace(/\.partial\.csv$|\.csv$/i, "");
  // Longest name first: `fxafc-gs` before `fxafc-g` before `fxafc`.
  const names = [...registry].sort((a, b) => b.length - a.length);
  return names.find((n) => stem.endsWith(`-${n}`) || stem === n) ?? null;
}

/** The index of the last row at or before time `t` (rows are in time order). */
export function rowAt(trace, t) {
  const ts = trace.data.t;
  let lo = 0;
  let hi = trace.rows - 1;
  if (t <= ts[0]) return 0;
  if (t >= ts[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (ts[mid] <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}
