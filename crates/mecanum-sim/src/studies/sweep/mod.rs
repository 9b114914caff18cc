//! Monte Carlo robustness sweeps: a sweep file names a base scenario, the
//! controllers, the number of samples and distributions over scenario
//! parameters; every (sample, controller) run becomes one result row.
//!
//! Determinism: sample `i` depends only on `(seed, i)` ([`sample`]), so
//! results do not depend on the thread count, the order of runs, sharding
//! (`--shard K/N`, [`run::Shard`]) or interruption ([`run`] resumes from its
//! journal).

pub mod row;
pub mod run;
pub mod sample;
pub mod spec;
pub mod summary;

pub use row::{RowMetrics, RunStatus, SweepRow};
pub use run::{
    Manifest, RunOptions, Shard, SweepError, SweepOutcome, SweepResults, merge_shards, read_shards,
    run_sweep, write_merged,
};
pub use spec::Sweep;
