//! The time grid's rules, which a scenario's checks and the runner's
//! settings both apply: a horizon, record interval or sample period is a
//! whole number of steps ([`is_multiple`]), and the detail window records
//! at most [`MAX_DETAIL_STEPS`] steps.

use mecanum_control::error::Num;

/// The most steps the detail window records (every step, held in memory:
/// about 40 MB at this bound).
pub const MAX_DETAIL_STEPS: u64 = 100_000;

/// True if `a / b` is a whole number >= 1, to 1e-9 relative precision
/// (a horizon or record interval that is a whole number of steps).
pub fn is_multiple(a: f64, b: f64) -> bool {
    let n = (a / b).round();
    n >= 1.0 && (n * b - a).abs() <= 1e-9 * a.abs().max(b)
}

/// Refuses a detail window of more than [`MAX_DETAIL_STEPS`] steps of `dt`.
pub fn check_detail_window(window: Option<[f64; 2]>, dt: f64) -> Result<(), String> {
    match window {
        Some([a, b]) if (b - a) / dt > MAX_DETAIL_STEPS as f64 => Err(format!(
            "the detail window [{}, {}] s records every step: {:.3e} steps at dt = {} s, at most {MAX_DETAIL_STEPS} (they are held in memory for the zoomed figures); narrow it",
            Num(a),
            Num(b),
            (b - a) / dt,
            Num(dt)
        )),
        _ => Ok(()),
    }
}
