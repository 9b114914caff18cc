//! **What is written and read back.** Every result file goes through this
//! layer: the output plan every command that writes names its files in
//! first ([`output_plan`]), one run's trace files ([`run_trace`]), the
//! atomic writers and the output directory's lock and record
//! ([`writers`]), the trace as CSV ([`writers::TraceWriter`],
//! [`writers::trace_csv`]) and read back ([`trace_file`]), the trace as
//! MCAP and MCAP logs read within limits ([`mcap_trace`]), a torque log for `replay` ([`torque_log`]) and a
//! robot's MCAP log ([`robot_log`]), the replay's own trace
//! ([`replay_trace`]), and the Markdown tables of the result
//! files ([`table`]).
//!
//! It stands on [`crate::simulation`] (a response, its trace rows, its
//! metrics) and knows nothing of the studies built on runs.

#[cfg(feature = "mcap")]
pub mod mcap_trace;
pub mod output_plan;
pub mod replay_trace;
#[cfg(feature = "mcap")]
pub mod robot_log;
#[cfg(feature = "mcap")]
pub mod run_trace;
pub mod table;
pub mod torque_log;
pub mod trace_file;
pub mod writers;
