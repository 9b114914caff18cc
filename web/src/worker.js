// The runs, off the page's thread: the WebAssembly simulator (crates/mecanum-wasm)
// runs each controller in turn and posts its progress and results. The page
// cancels a run by ending this worker and starting another.

import init, { Simulator } from "./pkg/mecanum_wasm.js";

let simulator = null;
let ready = null;

self.onmessage = async ({ data }) => {
  if (data.type === "init") {
    ready = init().then(() => {
      simulator = new Simulator();
      for (const [path, text] of data.files) simulator.add_file(path, text);
      self.postMessage({ type: "ready" });
    });
    return;
  }
  // A run posted right after the worker started waits for the module.
  await ready;
  if (data.type === "run") {
    const changes = JSON.stringify(data.changes);
    for (const controller of data.controllers) {
      const started = performance.now();
      try {
        const out = simulator.run(data.file, data.text, changes, controller, (share) =>
          self.postMessage({ type: "progress", controller, share }),
        );
        self.postMessage({
          type: "result",
          controller,
          ms: performance.now() - started,
          metrics_json: out.metrics_json,
          trace_csv: out.trace_csv,
          scenario_toml: out.scenario_toml,
          stopped: out.stopped ?? null,
        });
      } catch (e) {
        self.postMessage({ type: "error", controller, error: asPageError(e) });
        return;
      }
    }
    self.postMessage({ type: "done" });
  }
};

/** A thrown page error (JSON text), or any other exception, as `{kind, message, line, column}`. */
function asPageError(e) {
  if (typeof e === "string") {
    try {
      return JSON.parse(e);
    } catch {
      return { kind: "internal", message: e, line: 0, column: 0 };
    }
  }
  return { kind: "internal", message: String(e?.message ?? e), line: 0, column: 0 };
}
