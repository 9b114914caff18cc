//! A replay's trace: one row of the open-loop plant's state
//! ([`ReplaySample`]) and the CSV `mecanum replay` writes.

/// One replay output row: time, pose, world velocity, wheel speeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplaySample {
    /// Time, s.
    pub t: f64,
    /// `(x, y, theta, xdot, ydot, thetadot, w1, w2, w3, w4)`.
    pub values: [f64; 10],
    /// The (saturated) wheel torques held from `t`, N m: a replay's output
    /// is a motion log `identify` reads.
    pub torque: [f64; 4],
}

/// Column names of a replay trace.
pub const REPLAY_COLUMNS: [&str; 15] = [
    "t", "x", "y", "theta", "xdot", "ydot", "thetadot", "w1", "w2", "w3", "w4", "tau1", "tau2",
    "tau3", "tau4",
];

/// The CSV header of a replay trace, with its newline.
pub fn replay_header() -> String {
    let mut out = REPLAY_COLUMNS.join(",");
    out.push('\n');
    out
}

/// One replay row as CSV, appended to `out`.
pub fn push_replay_row(out: &mut String, s: &ReplaySample) {
    let mut row = [0.0; 15];
    row[0] = s.t;
    row[1..11].copy_from_slice(&s.values);
    row[11..].copy_from_slice(&s.torque);
    crate::files::trace_csv::push_row(out, &row);
}

/// A replay trace as CSV text.
pub fn replay_csv(samples: &[ReplaySample]) -> String {
    let mut out = replay_header();
    for s in samples {
        push_replay_row(&mut out, s);
    }
    out
}
