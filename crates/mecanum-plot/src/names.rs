//! The file stem of every figure, made in one place: the figure builders
//! name their files with these, and the commands list them among their
//! outputs before anything runs (so two outputs never share a path).
//! Each stem is written as `<stem>.png` and `<stem>.svg`
//! (`mecanum_sim::files::output_plan::FIGURE_SUFFIXES`).

/// The paper's figures of the nominal runs (Figs. 2 to 5).
pub const PAPER_NOMINAL: [&str; 4] = [
    "fig2-trajectory",
    "fig3-states",
    "fig4-torques",
    "fig5-errors",
];

/// The figures of the disturbed runs (Fig. 6 and the observers' estimates).
pub const PAPER_DISTURBED: [&str; 2] = ["fig6-disturbed", "fig-observers"];

/// The figures of one run (`mecanum run`) whose trace is `<run>.csv`:
/// `<run>-path`, `<run>-errors`, `<run>-torques`.
pub fn run_figures(run: &str) -> [String; 3] {
    ["path", "errors", "torques"].map(|what| format!("{run}-{what}"))
}

/// The overlay figures of one scenario (`mecanum compare`):
/// `<scenario>-errors`, `<scenario>-torques`, `<scenario>-grip`.
pub fn compare_figures(scenario: &str) -> [String; 3] {
    ["errors", "torques", "grip"].map(|what| format!("{scenario}-{what}"))
}

/// The noise figure of `mecanum check --out` for one scenario:
/// `<scenario>-noise-gain`.
pub fn noise_figure(scenario: &str) -> String {
    format!("{scenario}-noise-gain")
}

/// The sweep's figures: the ECDF, and the parameter scatter when the
/// sweep varies parameters.
pub const SWEEP_ECDF: &str = "sweep-ecdf";

/// See [`SWEEP_ECDF`].
pub const SWEEP_PARAMETERS: &str = "sweep-parameters";

/// The figure of `mecanum replay --out <stem>.csv` when the log has
/// measured poses: `<stem>-model-error`.
pub fn model_error_figure(replay_stem: &str) -> String {
    format!("{replay_stem}-model-error")
}

/// The figure of `mecanum tune`: the search's convergence.
pub const TUNE_CONVERGENCE: &str = "tune-convergence";

/// The figure of `mecanum identify`: the logged motion against the base
/// and the identified model's predictions.
pub const IDENTIFY_MOTION: &str = "identify-motion";
