// The time series under the animation (uPlot): |e| per axis with the funnel,
// each run's wheel torques with the limit (in the wheels' own colours), the
// velocities per axis. Every plot shares
// the cursor and shows the animation's time as a red line; a click on a
// plot moves the animation there.

import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import { WHEEL_COLORS } from "./robot.js";

const AXES = [
  { i: 1, name: "x", unit: "m" },
  { i: 2, name: "y", unit: "m" },
  { i: 3, name: "theta", unit: "rad" },
];

/** The plots of `runs` ([{label, color, trace}]) in `area`; returns an object to move the time cursor. */
export function makePlots(area, runs, { logScale, torqueLimit, onPick, getTime }) {
  for (const p of area._plots ?? []) p.destroy();
  area.innerHTML = "";
  const plots = [];
  const timeLine = {
    hooks: {
      draw: [
        (u) => {
          const t = getTime();
          const x = u.valToPos(t, "x", true);
          const ctx = u.ctx;
          ctx.save();
          ctx.strokeStyle = "#e00";
          ctx.lineWidth = 1.5;
          ctx.beginPath();
          ctx.moveTo(x, u.bbox.top);
          ctx.lineTo(x, u.bbox.top + u.bbox.height);
          ctx.stroke();
          ctx.restore();
        },
      ],
      ready: [
        (u) =>
          u.over.addEventListener("click", (ev) => {
            const rect = u.over.getBoundingClientRect();
            onPick(u.posToVal(ev.clientX - rect.left, "x"));
          }),
      ],
    },
  };
  const add = (title, series, data, yScale) => {
    const div = document.createElement("div");
    div.className = "plot";
    area.appendChild(div);
    const opts = {
      title,
      width: Math.max(300, div.clientWidth - 2),
      height: 220,
      cursor: { sync: { key: "mecanum" } },
      scales: { x: { time: false }, y: yScale ?? {} },
      axes: [{ label: "t (s)" }, { size: 70, values: yScale?.distr === 3 ? (u, splits) => splits.map((v) => (v == null ? "" : v.toExponential(0))) : undefined }],
      series: [{ label: "t" }, ...series],
      plugins: [timeLine],
    };
    plots.push(new uPlot(opts, data, div));
  };
  if (!runs.length) return { redraw() {} };
  // |e_i| with the scoring funnel eta_i (the first run's), per axis.
  for (const axis of AXES) {
    const sets = runs.map((r) => [r.trace.data.t, positive(r.trace.data[`e${axis.i}`], logScale)]);
    const funnel = runs[0].trace.data[`eta${axis.i}`];
    if (funnel) sets.push([runs[0].trace.data.t, positive(funnel, logScale)]);
    const series = runs.map((r) => ({ label: r.label, stroke: r.color, width: 1.5 }));
    if (funnel) series.push({ label: "funnel eta", stroke: "#969696", dash: [6, 4], width: 1.5 });
    add(`|e${axis.i}| (${axis.name}), ${axis.unit}`, series, uPlot.join(sets), logScale ? { distr: 3 } : {});
  }
  // Each run's wheel torques with the limit.
  for (const r of runs) {
    const t = r.trace.data.t;
    const limit = new Float64Array(t.length).fill(torqueLimit);
    const data = [t, ...[1, 2, 3, 4].map((w) => r.trace.data[`tau${w}`]), limit, limit.map((v) => -v)];
    const series = [1, 2, 3, 4].map((w) => ({ label: `tau${w}`, stroke: WHEEL_COLORS[w - 1], width: 1 }));
    series.push({ label: "limit", stroke: "#787878", dash: [4, 3] }, { label: "-limit", stroke: "#787878", dash: [4, 3] });
    add(`${r.label}: applied wheel torques, N m`, series, data, { range: [-1.1 * torqueLimit, 1.1 * torqueLimit] });
  }
  // Velocities, one plot per axis as for the errors: one line per run.
  for (const [name, unit] of [["xdot", "m/s"], ["ydot", "m/s"], ["thetadot", "rad/s"]]) {
    const withIt = runs.filter((r) => r.trace.data[name]);
    if (!withIt.length) continue;
    const sets = withIt.map((r) => [r.trace.data.t, r.trace.data[name]]);
    const series = withIt.map((r) => ({ label: r.label, stroke: r.color, width: 1.2 }));
    add(`${name}, ${unit}`, series, uPlot.join(sets));
  }
  area._plots = plots;
  return {
    redraw() {
      for (const p of plots) p.redraw(false, false);
    },
  };
}

/** |v|, with values a log scale cannot show (0, NaN) as gaps. */
function positive(values, logScale) {
  const out = new Array(values.length);
  for (let i = 0; i < values.length; i++) {
    const a = Math.abs(values[i]);
    out[i] = Number.isFinite(a) && (!logScale || a > 0) ? a : null;
  }
  return out;
}
