//! Gain tuning over a distribution of scenarios (`mecanum tune`): a tuning
//! file names a sweep (its base scenario and its samples), the controller,
//! the parameters with their bounds and an objective built from the metric
//! columns; CMA-ES searches the parameters, every candidate running on the
//! same samples.
//!
//! - [`spec`]: the tuning file and its checks;
//! - [`score`]: a candidate's objective over its samples;
//! - [`search`]: the search, its journal and resuming;
//! - [`report`]: `best.toml`, `tune.json`, `tune.md`.

pub mod report;
pub mod score;
pub mod search;
pub mod spec;

pub use score::Score;
pub use search::{
    Evaluation, StopReason, TuneError, TuneOptions, TuneOutcome, TuneResults, evaluate, run_tuning,
};
pub use spec::Tuning;
