//! **What is written and read back.** Every result file goes through this
//! layer:
//! - the output plan, in which every command that writes names its files
//!   first ([`output_plan`]);
//! - atomic writers and the output directory's lock and record
//!   ([`writers`]);
//! - the trace as CSV, written and read back ([`trace_csv`]), and as MCAP,
//!   with MCAP logs read within limits ([`mcap_trace`]); one run's trace
//!   files, complete or partial ([`run_trace`]);
//! - what `replay` reads and writes: a torque log ([`torque_log`]), a
//!   robot's MCAP log ([`robot_log`]), the replay's own trace
//!   ([`replay_trace`]);
//! - what `identify` reads: a robot's motion log ([`motion_log`]);
//! - the Markdown tables of the result files ([`table`]).
//!
//! It stands on [`crate::simulation`] (a response, its trace rows, its
//! metrics) and knows nothing of the studies built on runs.

#[cfg(feature = "mcap")]
pub mod mcap_trace;
pub mod motion_log;
pub mod output_plan;
pub mod replay_trace;
#[cfg(feature = "mcap")]
pub mod robot_log;
#[cfg(feature = "mcap")]
pub mod run_trace;
pub mod table;
pub mod torque_log;
pub mod trace_csv;
pub mod writers;
