// The sliders: the main gains, the funnel and the sensor noise, each bound
// to the key path `--set` takes (`controllers.fxafc-g.gains.lambda_f`). An
// array whose entries are equal (per-axis gains) is set as one value,
// `[v, v, v]`, as a tuning file sets it; otherwise each entry has its own
// slider (`sensor.pose_noise[2]`). Sliders move on a log scale over a fixed
// range per key (widened to hold the file's value), so a slider's position
// shows its value: a gain of 100 sits further right than one of 2.

/** Keys within a controller's table, with what they are. */
/** Keys within a controller's table, with what they are and the slider's range. */
const CONTROLLER_KEYS = [
  ["gains.a_position", "a_1..a_3: position gains of the FXAFC laws", 0.1, 1000],
  ["gains.a_velocity", "a_4..a_6: velocity gains of the FXAFC laws", 0.1, 1000],
  ["gains.lambda_f", "lambda_f: the error transform's gain", 0.1, 1000],
  ["gains.psi", "psi: the fuzzy weights' leakage", 1e-4, 10],
  ["gains.k1", "k1: STSMC's proportional gain of the super-twisting term", 0.01, 100],
  ["gains.k2", "k2: STSMC's integral gain of the super-twisting term", 0.001, 100],
  ["gains.lambda", "lambda: STSMC's sliding-surface slope", 0.01, 100],
  ["funnel.eta0", "eta0: the funnel's width at t = 0 (m or rad)", 0.01, 1000],
  ["funnel.eta_inf", "eta_inf: the funnel's final width (m or rad)", 1e-4, 1],
  ["funnel.decay_rate", "decay_rate: how fast the funnel narrows (1/s)", 0.01, 100],
];

const SENSOR_KEYS = [
  ["sensor.pose_noise", "standard deviation of the pose noise (m, m, rad)", 1e-6, 0.1],
  ["sensor.velocity_noise", "standard deviation of the velocity noise (m/s, m/s, rad/s)", 1e-5, 1],
];

function lookup(table, path) {
  return path.split(".").reduce((t, k) => (t == null ? undefined : t[k]), table);
}

function logSlider(key, value, help, [low, high]) {
  const lo = Math.log(Math.min(low, value / 3));
  const hi = Math.log(Math.max(high, value * 3));
  return {
    key,
    value,
    help,
    toSlider: (v) => (v > 0 ? ((Math.log(v) - lo) / (hi - lo)) * 1000 : 0),
    fromSlider: (s) => Number(Math.exp(lo + (s / 1000) * (hi - lo)).toPrecision(3)),
    text: (v) => String(v),
    fromText: (text) => Number(text),
  };
}

function arraySlider(key, value, length, help, range) {
  const s = logSlider(key, value, help, range);
  s.text = (v) => `[${Array(length).fill(String(v)).join(", ")}]`;
  s.fromText = (text) => Number(text.replace(/^\[/, "").split(",")[0]);
  return s;
}

/** The sliders for `controllers` of `scenario` (the file's values, without changes). */
export function slidersFor(scenario, controllers) {
  const out = [];
  const add = (key, v, help, range) => {
    if (typeof v === "number" && v > 0) out.push(logSlider(key, v, help, range));
    else if (Array.isArray(v) && v.length && v.every((x) => typeof x === "number" && x > 0)) {
      if (v.every((x) => x === v[0])) out.push(arraySlider(key, v[0], v.length, help, range));
      else v.forEach((x, i) => out.push(logSlider(`${key}[${i}]`, x, help, range)));
    }
  };
  for (const c of controllers) {
    const table = scenario.controllers?.[c];
    if (!table) continue;
    for (const [k, help, lo, hi] of CONTROLLER_KEYS) add(`controllers.${c}.${k}`, lookup(table, k), help, [lo, hi]);
  }
  for (const [k, help, lo, hi] of SENSOR_KEYS) add(k, lookup(scenario, k), help, [lo, hi]);
  return out;
}
