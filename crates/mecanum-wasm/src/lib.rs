//! # mecanum-wasm
//!
//! The simulator of **mecanum** for a browser page: the same scenario
//! schema, runner and metrics as the `mecanum` CLI, compiled to WebAssembly
//! (`wasm32-unknown-unknown`) and called from JavaScript through
//! `wasm-bindgen`. The page (`web/` in the repository) runs it in a Web
//! Worker. What the page asks is in [`page`], plain Rust tested natively;
//! this file only converts between it and JavaScript values.
//!
//! From JavaScript:
//!
//! ```js
//! const sim = new Simulator();
//! sim.add_file("scenarios/paper-nominal.toml", text); // files a scenario may extend
//! const description = JSON.parse(sim.describe("scenarios/paper-nominal.toml", text, "[]"));
//! const out = sim.run("scenarios/paper-nominal.toml", text,
//!                     JSON.stringify([["simulation.dt", "1e-3"]]), "fxafc-g",
//!                     (share) => postMessage({ progress: share }));
//! out.metrics_json; out.trace_csv; out.scenario_toml; out.stopped;
//! ```
//!
//! A problem is thrown as the JSON text of a [`page::PageError`]: the CLI's
//! one-line message, with the line and column in the scenario text.
#![deny(missing_docs)]

pub mod page;

use wasm_bindgen::prelude::*;

/// The simulator a page holds: the files scenarios may read by path.
#[wasm_bindgen]
#[derive(Default)]
pub struct Simulator {
    files: Vec<(String, String)>,
}

#[wasm_bindgen]
impl Simulator {
    /// A simulator with no files.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Simulator {
        Simulator::default()
    }

    /// Makes `text` readable at `path` (a scenario that others extend, a
    /// pose table), replacing an earlier file of that path.
    pub fn add_file(&mut self, path: String, text: String) {
        self.files.retain(|(p, _)| *p != path);
        self.files.push((path, text));
    }

    /// The scenario `text` (named `file`) with `changes` (JSON
    /// `[[key, value], ...]`, as `--set key=value`), described as JSON
    /// ([`page::Description`]).
    pub fn describe(&self, file: &str, text: &str, changes: &str) -> Result<String, JsValue> {
        let scenario = self.load(file, text, changes)?;
        serde_json::to_string(&page::describe(&scenario)).map_err(|e| thrown_text(&e))
    }

    /// Runs `controller` on the scenario `text` with `changes`;
    /// `progress(share)` is called every hundredth of the horizon.
    pub fn run(
        &self,
        file: &str,
        text: &str,
        changes: &str,
        controller: &str,
        progress: &js_sys::Function,
    ) -> Result<page::RunOutput, JsValue> {
        let scenario = self.load(file, text, changes)?;
        let mut report = |share: f64| {
            let _ = progress.call1(&JsValue::NULL, &JsValue::from_f64(share));
        };
        page::run(&scenario, controller, &mut report).map_err(|e| thrown(&e))
    }
}

impl Simulator {
    fn load(
        &self,
        file: &str,
        text: &str,
        changes: &str,
    ) -> Result<mecanum_sim::Scenario, JsValue> {
        let changes: Vec<page::Change> = serde_json::from_str(changes)
            .map_err(|e| thrown_text(&format!("changes: {e}; give [[key, value], ...]")))?;
        page::load(&self.files, file, text, &changes).map_err(|e| thrown(&e))
    }
}

/// A page error as the JSON text JavaScript catches.
fn thrown(e: &page::PageError) -> JsValue {
    JsValue::from_str(&serde_json::to_string(e).expect("errors serialise"))
}

/// A problem of the bridge itself (not of the scenario).
fn thrown_text(e: &dyn std::fmt::Display) -> JsValue {
    thrown(&page::PageError {
        kind: page::ErrorKind::Change,
        message: e.to_string(),
        file: String::new(),
        line: 0,
        column: 0,
        key: String::new(),
    })
}
