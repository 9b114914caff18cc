// The page: scenario and controllers, sliders bound to `--set` key paths,
// runs in a Web Worker, the animated top view, the linked plots, the
// metrics and the downloads. `window.mecanum` exposes the state the browser
// tests read (tests/browser.mjs).

import init, { Simulator } from "./pkg/mecanum_wasm.js";
import { parseTrace, controllerOfFile } from "./trace.js";
import { drawFrame, viewMap, worldBox, WHEEL_COLORS } from "./robot.js";
import { makePlots } from "./plots.js";
import { slidersFor } from "./sliders.js";

const $ = (id) => document.getElementById(id);
const state = {
  files: new Map(), // path -> text: the shipped scenarios and the tables they read
  colors: {}, // controller -> #rrggbb, the project's
  simulator: null, // for checks on this thread; runs go to the worker
  worker: null,
  workerReady: null,
  file: "",
  base: null, // the description of the text without changes
  description: null,
  changes: new Map(), // key path -> value text, from the sliders
  selected: new Set(["fxafc-g", "stsmc"]),
  runs: [], // [{label, controller, color, trace, csv, metricsJson, scenarioToml, stopped, ms}]
  running: false,
  pendingRun: false,
  t: 0,
  tEnd: 0,
  playing: false,
  speed: 1,
  box: null,
  geometry: { L1: 0.35, L2: 0.25, r: 0.05 },
  torqueLimit: 12,
  plots: { redraw() {} },
  frames: { count: 0, total: 0, max: 0, durations: [] },
};
window.mecanum = {
  ready: false,
  state,
  results: {},
  timings: {}, // controller -> the run times in ms, one per run
  frames: state.frames,
  /** The canvas pixel of world point (x, y) in the current view. */
  toPixel: (x, y) => {
    const canvas = $("robot");
    const m = viewMap(canvas.width, canvas.height, state.runs.length, state.box);
    return [m.px(x), m.py(y)];
  },
};

async function start() {
  const loadStart = performance.now();
  const project = await (await fetch("./project.json")).json();
  state.colors = project.colors;
  if (Array.isArray(project.wheel_colors)) WHEEL_COLORS.splice(0, WHEEL_COLORS.length, ...project.wheel_colors);
  await Promise.all(
    project.files.map(async (path) => state.files.set(path, await (await fetch(`./${path}`)).text())),
  );
  await init();
  state.simulator = new Simulator();
  for (const [path, text] of state.files) state.simulator.add_file(path, text);
  startWorker();
  const select = $("scenario-select");
  for (const path of project.scenarios) select.add(new Option(path.replace(/^scenarios\//, ""), path));
  select.value = project.scenarios.includes("scenarios/paper-nominal.toml") ? "scenarios/paper-nominal.toml" : project.scenarios[0];
  select.onchange = () => openScenario(select.value);
  openScenario(select.value);
  wire();
  requestAnimationFrame(tick);
  await state.workerReady;
  $("run").disabled = false;
  status("ready");
  window.mecanum.ready = true;
  window.mecanum.readyMs = performance.now() - loadStart;
  window.mecanum.sinceNavigationMs = performance.now();
  // Something to see at once: the default scenario's short run.
  if (!state.running && !state.runs.length) run();
}

function startWorker() {
  state.worker?.terminate();
  state.worker = new Worker(new URL("./worker.js", import.meta.url), { type: "module" });
  state.workerReady = new Promise((resolve) => {
    state.worker.onmessage = ({ data }) => (data.type === "ready" ? resolve() : onWorkerMessage(data));
  });
  state.worker.onerror = (e) => showError({ message: `the simulator's worker failed: ${e.message}` });
  state.worker.postMessage({ type: "init", files: [...state.files] });
}

/** The horizon and step the page runs by default: short and fast. */
const PAGE_T_END = 30;
const PAGE_DT = 1e-3;

function openScenario(path) {
  state.file = path;
  state.changes.clear();
  $("editor").value = state.files.get(path);
  // The boxes show what will run: the file's horizon and step, or the
  // page's 30 s at 1 ms when the file's are longer or finer.
  $("t-end").value = "";
  $("dt").value = "";
  if (describe(true)) {
    const sim = state.base.scenario.simulation;
    $("t-end").value = String(Math.min(sim.t_end, PAGE_T_END));
    $("dt").value = String(sim.dt < PAGE_DT && isMultiple(PAGE_DT, sim.dt) ? PAGE_DT : sim.dt);
    describe(false);
  }
}

/** True if `a` is a whole multiple of `b` (within rounding). */
function isMultiple(a, b) {
  const n = Math.round(a / b);
  return n >= 1 && Math.abs(a - n * b) <= 1e-9 * a;
}

/** Checks the editor's text with the changes; rebuilds the controls when `rebuild`. */
function describe(rebuild) {
  const text = $("editor").value;
  try {
    state.base = JSON.parse(state.simulator.describe(state.file, text, "[]"));
    state.description = JSON.parse(state.simulator.describe(state.file, text, JSON.stringify(changes())));
    hideError();
  } catch (e) {
    showError(pageError(e));
    return false;
  }
  const d = state.description;
  const s = d.scenario;
  state.geometry = { L1: s.robot.half_length, L2: s.robot.half_width, r: s.robot.wheel_radius };
  state.torqueLimit = s.actuator.torque_limit;
  if (rebuild) {
    buildControllers(d);
    buildSliders();
  }
  updateCommand();
  return true;
}

function changes() {
  const out = [...state.changes];
  for (const [id, key] of [["t-end", "simulation.t_end"], ["dt", "simulation.dt"]]) {
    const v = $(id).value.trim();
    if (v !== "") out.push([key, v]);
  }
  return out;
}

function buildControllers(d) {
  const box = $("controllers");
  box.innerHTML = "";
  for (const c of d.controllers) {
    const label = document.createElement("label");
    label.className = "check";
    const input = document.createElement("input");
    input.type = "checkbox";
    input.value = c;
    input.checked = state.selected.has(c);
    input.onchange = () => {
      input.checked ? state.selected.add(c) : state.selected.delete(c);
      buildSliders();
      updateCommand();
    };
    const swatch = document.createElement("span");
    swatch.style.cssText = `display:inline-block;width:12px;height:12px;margin:0 4px;background:${state.colors[c]}`;
    label.append(input, swatch, c.toUpperCase());
    box.appendChild(label);
  }
}

function buildSliders() {
  const area = $("sliders");
  area.innerHTML = "";
  const controllers = state.description.controllers.filter((c) => state.selected.has(c));
  for (const def of slidersFor(state.base.scenario, controllers)) {
    const row = document.createElement("div");
    row.className = "slider";
    const name = document.createElement("code");
    // Broken only after a dot: each part of the key path stays whole.
    def.key.split(".").forEach((part, i, parts) => {
      const span = document.createElement("span");
      span.textContent = i < parts.length - 1 ? `${part}.` : part;
      name.append(span, document.createElement("wbr"));
    });
    name.title = def.help;
    const range = document.createElement("input");
    range.type = "range";
    range.min = 0;
    range.max = 1000;
    range.dataset.key = def.key;
    const field = document.createElement("input");
    field.type = "number";
    field.step = "any";
    const current = state.changes.has(def.key) ? def.fromText(state.changes.get(def.key)) : def.value;
    field.value = current;
    range.value = def.toSlider(current);
    const set = (v, fromField) => {
      if (!fromField) field.value = v;
      else range.value = def.toSlider(v);
      state.changes.set(def.key, def.text(v));
      if (describe(false)) scheduleRun();
    };
    range.oninput = () => set(def.fromSlider(Number(range.value)), false);
    field.onchange = () => set(Number(field.value), true);
    row.append(name, range, field);
    area.appendChild(row);
  }
}

function updateCommand() {
  const edited = $("editor").value !== state.files.get(state.file);
  const file = edited ? "scenario.toml" : state.file;
  const options = [];
  for (const [k, v] of state.changes) options.push(`--set '${k}=${v}'`);
  if ($("t-end").value.trim()) options.push(`--t-end ${$("t-end").value.trim()}`);
  if ($("dt").value.trim()) options.push(`--dt ${$("dt").value.trim()}`);
  const controllers = [...state.selected].filter((c) => state.description?.controllers.includes(c));
  const lines = controllers.map((c) => [`mecanum run ${file} --controller ${c} --out run-${c}`, ...options].join(" "));
  $("cli-command").textContent = lines.join("\n") + (edited ? "\n(scenario.toml: the edited text, from its download)" : "");
}

let runTimer = null;
function scheduleRun() {
  // Only a view of the page's own runs is run again (not opened traces).
  if (!$("auto-run").checked || !state.runs.some((r) => r.computed)) return;
  clearTimeout(runTimer);
  runTimer = setTimeout(() => run(), 300);
}

function run() {
  if (!describe(false)) return;
  if (state.running) {
    cancel(true);
  }
  const controllers = state.description.controllers.filter((c) => state.selected.has(c));
  if (!controllers.length) {
    showError({ message: "choose at least one controller" });
    return;
  }
  state.running = true;
  state.pending = { controllers, results: [], started: performance.now() };
  $("run").disabled = true;
  $("cancel").disabled = false;
  $("progress").value = 0;
  status(`running ${controllers.join(", ")}...`);
  window.mecanum.runFinished = false;
  state.worker.postMessage({ type: "run", file: state.file, text: $("editor").value, changes: changes(), controllers });
}

/** Ends the run in progress by ending its worker; another takes its place. */
function cancel(forNewRun) {
  startWorker();
  state.running = false;
  state.pending = null;
  $("cancel").disabled = true;
  $("progress").value = 0;
  if (forNewRun) return;
  $("run").disabled = true;
  state.workerReady.then(() => ($("run").disabled = state.running));
  status("cancelled");
}

function onWorkerMessage(m) {
  const p = state.pending;
  if (!p) return;
  const index = p.controllers.indexOf(m.controller);
  if (m.type === "progress") {
    $("progress").value = (index + m.share) / p.controllers.length;
  } else if (m.type === "result") {
    p.results.push(m);
  } else if (m.type === "error") {
    state.running = false;
    $("run").disabled = false;
    $("cancel").disabled = true;
    showError(m.error);
    status("failed");
    window.mecanum.runFinished = true;
  } else if (m.type === "done") {
    state.running = false;
    $("run").disabled = false;
    $("cancel").disabled = true;
    finished(p.results);
  }
}

function finished(results) {
  const stopped = results.filter((r) => r.stopped);
  state.runs = results.map((r) => {
    const metrics = JSON.parse(r.metrics_json).runs[0];
    return {
      label: r.controller.toUpperCase() + (r.stopped ? " (stopped)" : ""),
      computed: true,
      controller: r.controller,
      color: state.colors[r.controller] ?? "#000000",
      trace: parseTrace(r.trace_csv, `${metrics.scenario}-${r.controller}.csv`),
      stem: `${metrics.scenario}-${r.controller}`,
      csv: r.trace_csv,
      metricsJson: r.metrics_json,
      metrics,
      scenarioToml: r.scenario_toml,
      stopped: r.stopped,
      ms: r.ms,
    };
  });
  for (const r of state.runs) {
    window.mecanum.results[r.controller] = { metricsJson: r.metricsJson, ms: r.ms, stopped: r.stopped, csv: r.csv };
    (window.mecanum.timings[r.controller] ??= []).push(r.ms);
  }
  status(
    results.map((r) => `${r.controller} ${r.ms.toFixed(0)} ms`).join(", ") +
      (stopped.length ? `; stopped early: ${stopped.map((r) => `${r.controller}: ${r.stopped}`).join("; ")}` : ""),
  );
  if (stopped.length) showError({ message: stopped.map((r) => `${r.controller}: ${r.stopped} (the trace and metrics are up to then)`).join("\n") });
  $("progress").value = 1;
  show(state.runs);
  metricsTable(state.runs);
  downloads(state.runs);
  state.t = 0;
  state.playing = true;
  $("play").textContent = "Pause";
  window.mecanum.runFinished = true;
  window.mecanum.runs += 1;
}
window.mecanum.runs = 0;

/** Shows traces (computed or loaded) in the animation and the plots. */
function show(runs) {
  state.tEnd = Math.max(...runs.map((r) => r.trace.data.t[r.trace.rows - 1]));
  state.box = worldBox(runs, state.geometry);
  $("scrub").max = state.tEnd;
  state.plots = makePlots($("plot-area"), runs, {
    logScale: $("log-scale").checked,
    torqueLimit: state.torqueLimit,
    onPick: (t) => setTime(t),
    getTime: () => state.t,
  });
  needsDraw = true;
  plotTime = null;
}

/** The figures a reader looks at first, in this order, with their names. */
const HEADLINE = [
  ["overall.ss_rmse", "ss_rmse: steady-state RMS error (m, rad)"],
  ["overall.rmse", "rmse: RMS error over the run (m, rad)"],
  ["overall.settle_time", "settle time (s)"],
  ["overall.prescribed_funnel_kept", "inside the paper's funnel"],
  ["torque.max_abs_tau_cmd", "max |tau_cmd|, before saturation (N m)"],
  ["torque.sat_fraction", "share of steps saturated"],
  ["torque.chattering_tv_rate", "TV rate, steady state (N m/s)"],
  ["torque.energy", "energy (N^2 m^2 s)"],
];

function metricsTable(runs) {
  const flat = runs.map((r) => flatten(r.metrics));
  const keys = Object.keys(flat[0] ?? {});
  const head = `<tr><th>metric</th>${runs.map((r) => `<th style="color:${r.color}">${r.controller}</th>`).join("")}</tr>`;
  const row = (k, label) =>
    `<tr><td title="${k}">${label}</td>${flat.map((f) => `<td title="${f[k]}">${f[k] == null ? "-" : format(f[k])}</td>`).join("")}</tr>`;
  const headline = HEADLINE.filter(([k]) => keys.includes(k)).map(([k, label]) => row(k, label));
  // The rest: overall and torque figures, then the axes x, y, theta; labels
  // and metadata and the rows no run has a value for left out.
  const shown = new Set(HEADLINE.map(([k]) => k));
  const group = (k) => (k.startsWith("overall.") ? 0 : k.startsWith("torque.") ? 1 : k.startsWith("axes.x.") ? 2 : k.startsWith("axes.y.") ? 3 : k.startsWith("axes.theta.") ? 4 : 5);
  const rest = keys
    .filter((k) => !shown.has(k) && group(k) < 5 && flat.some((f) => f[k] != null))
    .sort((a, b) => group(a) - group(b))
    .map((k) => row(k, k));
  const transient = runs.filter((r) => r.metrics.overall?.steady_state_in_transient);
  const note = transient.length
    ? `<p class="hint">${transient.map((r) => r.controller).join(", ")}: the steady-state window opened at ${transient[0].metrics.overall.steady_state_from} s, before the run settled, so ss_rmse and the other steady-state figures measure the transient. Lengthen t_end.</p>`
    : "";
  $("metrics").innerHTML =
    `<table class="metrics">${head}${headline.join("")}</table>${note}` +
    `<details><summary>every figure (${rest.length} more)</summary><table class="metrics">${head}${rest.join("")}</table></details>`;
}

function flatten(obj, prefix = "", out = {}) {
  for (const [k, v] of Object.entries(obj)) {
    const key = prefix ? `${prefix}.${k}` : k;
    if (v !== null && typeof v === "object" && !Array.isArray(v)) flatten(v, key, out);
    else out[key] = Array.isArray(v) ? JSON.stringify(v) : v;
  }
  return out;
}

function format(v) {
  if (typeof v !== "number") return String(v);
  if (v === 0 || !Number.isFinite(v)) return String(v);
  return Math.abs(v) >= 1e-3 && Math.abs(v) < 1e6 ? Number(v.toPrecision(6)).toString() : v.toExponential(4);
}

function downloads(runs) {
  const area = $("downloads");
  for (const a of area.querySelectorAll("a")) URL.revokeObjectURL(a.href);
  area.innerHTML = "";
  const link = (name, text, type) => {
    const a = document.createElement("a");
    a.className = "download";
    a.download = name;
    a.textContent = name;
    a.href = URL.createObjectURL(new Blob([text], { type }));
    area.appendChild(a);
  };
  for (const r of runs) {
    link(`${r.stem}.csv`, r.csv, "text/csv");
    link(`${r.stem}-metrics.json`, r.metricsJson, "application/json");
  }
  link("scenario.toml", $("editor").value, "application/toml");
  if (runs[0]) link("scenario-as-run.toml", "# The scenario as the page ran it, every value written out (sliders included).\n" + runs[0].scenarioToml, "application/toml");
}

async function openTraces(fileList) {
  const registry = state.description?.registry ?? [];
  const runs = [];
  try {
    for (const f of fileList) {
      const controller = controllerOfFile(f.name, registry);
      runs.push({
        label: f.name.replace(/\.csv$/i, ""),
        controller,
        color: (controller && state.colors[controller]) || ["#000000", "#8c564b", "#e377c2"][runs.length % 3],
        trace: parseTrace(await f.text(), f.name),
      });
    }
  } catch (e) {
    showError({ message: e.message });
    return;
  }
  hideError();
  state.runs = runs;
  show(runs);
  $("metrics").innerHTML = `<p class="hint">Opened ${runs.length} trace file(s); drawn with the chassis, wheels and torque limit of the scenario chosen above (${state.file}). Metrics come with runs, not with traces.</p>`;
  status(`opened ${runs.map((r) => r.label).join(", ")}`);
  state.t = 0;
  state.playing = true;
  $("play").textContent = "Pause";
  window.mecanum.loaded = runs.map((r) => ({ label: r.label, rows: r.trace.rows }));
}

function setTime(t) {
  state.t = Math.max(0, Math.min(state.tEnd, t));
  needsDraw = true;
}

let needsDraw = true;
let lastFrame = null;
let lastPlotRedraw = 0;
let plotTime = null;
function tick(now) {
  if (state.playing && lastFrame !== null) {
    state.t += ((now - lastFrame) / 1000) * state.speed;
    if (state.t >= state.tEnd) {
      state.t = state.tEnd;
      state.playing = false;
      $("play").textContent = "Play";
    }
    needsDraw = true;
  }
  lastFrame = now;
  if (needsDraw) {
    const canvas = $("robot");
    const ctx = canvas.getContext("2d");
    const t0 = performance.now();
    drawFrame(ctx, canvas.width, canvas.height, state.runs, state.t, state.geometry, state.torqueLimit, state.box);
    const ms = performance.now() - t0;
    const f = state.frames;
    f.count += 1;
    f.total += ms;
    f.max = Math.max(f.max, ms);
    if (f.durations.length < 10000) f.durations.push(ms);
    $("scrub").value = state.t;
    $("time").textContent = `t = ${state.t.toFixed(2)} s`;
    needsDraw = false;
  }
  // The plots' time line follows at most ten times a second.
  if (plotTime !== state.t && now - lastPlotRedraw > 100) {
    state.plots.redraw();
    plotTime = state.t;
    lastPlotRedraw = now;
  }
  requestAnimationFrame(tick);
}

function wire() {
  $("run").onclick = () => run();
  $("cancel").onclick = () => cancel(false);
  let editTimer = null;
  $("editor").oninput = () => {
    clearTimeout(editTimer);
    editTimer = setTimeout(() => describe(true), 300);
  };
  for (const id of ["t-end", "dt"]) $(id).onchange = () => describe(false) && scheduleRun();
  $("play").onclick = () => {
    if (!state.playing && state.t >= state.tEnd) state.t = 0;
    state.playing = !state.playing;
    $("play").textContent = state.playing ? "Pause" : "Play";
  };
  $("scrub").oninput = () => {
    state.playing = false;
    $("play").textContent = "Play";
    setTime(Number($("scrub").value));
  };
  $("speed").onchange = () => (state.speed = Number($("speed").value));
  $("log-scale").onchange = () => state.runs.length && show(state.runs);
  $("open-csv").onchange = (e) => openTraces([...e.target.files]);
  const canvas = $("robot");
  canvas.ondragover = (e) => {
    e.preventDefault();
    canvas.classList.add("drop");
  };
  canvas.ondragleave = () => canvas.classList.remove("drop");
  canvas.ondrop = (e) => {
    e.preventDefault();
    canvas.classList.remove("drop");
    openTraces([...e.dataTransfer.files]);
  };
}

function status(text) {
  $("status").textContent = text;
}

function pageError(e) {
  if (typeof e === "string") {
    try {
      return JSON.parse(e);
    } catch {
      return { message: e };
    }
  }
  return { message: String(e?.message ?? e) };
}

function showError(e) {
  const box = $("error");
  box.hidden = false;
  box.textContent = e.message;
  window.mecanum.lastError = e;
  if (e.kind === "scenario" && e.line > 0 && e.file === state.file) {
    const editor = $("editor");
    editor.closest("details").open = true;
    const lines = editor.value.split("\n");
    const start = lines.slice(0, e.line - 1).join("\n").length + (e.line > 1 ? 1 : 0);
    editor.setSelectionRange(start, start + (lines[e.line - 1] ?? "").length);
    const style = getComputedStyle(editor);
    const lineHeight = parseFloat(style.lineHeight) || 1.2 * parseFloat(style.fontSize);
    editor.scrollTop = Math.max(0, (e.line - 4) * lineHeight);
  }
}

function hideError() {
  $("error").hidden = true;
  window.mecanum.lastError = null;
}

start().catch((e) => {
  showError({ message: `the page could not start: ${e.message ?? e}` });
  console.error(e);
});
