//! The one rule for the values that depend on the step and the horizon when
//! overrides change them: `--set`, `--t-end` and `--dt` of every command, a
//! sweep's `[overrides]` and `--set`, and Python's `Scenario.with_overrides`
//! all go through [`follow_horizon`].
//!
//! - A window that the new horizon no longer holds and that the same
//!   overrides do not set keeps its fraction of the horizon:
//!   `simulation.steady_state_from` if it is at or past `t_end`, and
//!   `simulation.detail_window` if it ends past `t_end`. With the paper's
//!   scenarios and `t_end = 20`, `steady_state_from = 20` becomes 4 and
//!   `detail_window = [60, 62]` becomes `[12, 12.4]`. A window that still
//!   fits is kept as it is.
//! - A `simulation.record_interval` that is no longer a whole number of
//!   steps `dt`, and that the overrides do not set, becomes the nearest
//!   whole number of steps (at least one).
//!
//! A value the overrides set is never changed: if it does not fit, the
//! scenario's validation refuses it, naming every key that does not fit
//! with values that would.

use crate::simulation::time_grid::is_multiple;

/// Applies the module's rule to `after`, the scenario table `before` with
/// the overrides of keys `set` (key paths as given) applied.
pub fn follow_horizon(before: &toml::Table, after: &mut toml::Table, set: &[&str]) {
    let sets = |key: &str| {
        set.iter().any(|k| {
            *k == "simulation"
                || k.strip_prefix("simulation.")
                    .is_some_and(|rest| rest == key || rest.starts_with(&format!("{key}[")))
        })
    };
    let old_t_end = before
        .get("simulation")
        .and_then(|s| number(s.get("t_end")));
    let Some(simulation) = after.get_mut("simulation").and_then(|s| s.as_table_mut()) else {
        return;
    };
    let finite_positive = |v: Option<f64>| v.filter(|v| v.is_finite() && *v > 0.0);
    if let (Some(t0), Some(t1)) = (
        finite_positive(old_t_end),
        finite_positive(number(simulation.get("t_end"))),
    ) {
        // `v t1 / t0`, multiplied first: 60 of 100 s is 12 of 20 s exactly.
        let scaled = |v: f64| v * t1 / t0;
        if !sets("steady_state_from") {
            if let Some(from) = number(simulation.get("steady_state_from")) {
                if from >= t1 {
                    simulation.insert("steady_state_from".into(), toml::Value::Float(scaled(from)));
                }
            }
        }
        if !sets("detail_window") {
            if let Some([a, b]) = window(simulation.get("detail_window")) {
                if b > t1 {
                    simulation.insert(
                        "detail_window".into(),
                        toml::Value::Array(vec![
                            toml::Value::Float(scaled(a)),
                            toml::Value::Float(scaled(b)),
                        ]),
                    );
                }
            }
        }
    }
    if !sets("record_interval") {
        if let (Some(dt), Some(interval)) = (
            finite_positive(number(simulation.get("dt"))),
            finite_positive(number(simulation.get("record_interval"))),
        ) {
            if !is_multiple(interval, dt) {
                let steps = (interval / dt).round().max(1.0);
                simulation.insert("record_interval".into(), toml::Value::Float(steps * dt));
            }
        }
    }
}

/// A TOML number as f64.
fn number(value: Option<&toml::Value>) -> Option<f64> {
    match value? {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// A two-number TOML array.
fn window(value: Option<&toml::Value>) -> Option<[f64; 2]> {
    match value?.as_array()?.as_slice() {
        [a, b] => Some([number(Some(a))?, number(Some(b))?]),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn simulation(text: &str) -> toml::Table {
        toml::from_str(&format!("[simulation]\n{text}")).unwrap()
    }

    fn get(table: &toml::Table, key: &str) -> toml::Value {
        table["simulation"][key].clone()
    }

    #[test]
    fn windows_outside_a_shorter_horizon_keep_their_fraction_of_it() {
        let before = simulation(
            "t_end = 100.0\ndt = 1e-4\nrecord_interval = 0.01\nsteady_state_from = 20.0\ndetail_window = [60.0, 62.0]",
        );
        let mut after = before.clone();
        after["simulation"]["t_end"] = toml::Value::Float(20.0);
        follow_horizon(&before, &mut after, &["simulation.t_end"]);
        assert_eq!(get(&after, "steady_state_from").as_float(), Some(4.0));
        let w = get(&after, "detail_window");
        let w: Vec<f64> = w
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        assert!(
            (w[0] - 12.0).abs() < 1e-12 && (w[1] - 12.4).abs() < 1e-12,
            "{w:?}"
        );
        // Windows that still fit are kept.
        let mut after = before.clone();
        after["simulation"]["t_end"] = toml::Value::Float(70.0);
        follow_horizon(&before, &mut after, &["simulation.t_end"]);
        assert_eq!(get(&after, "steady_state_from").as_float(), Some(20.0));
        assert_eq!(get(&after, "detail_window"), get(&before, "detail_window"));
    }

    #[test]
    fn values_the_overrides_set_are_never_changed() {
        let before = simulation(
            "t_end = 100.0\ndt = 1e-4\nrecord_interval = 0.01\nsteady_state_from = 20.0\ndetail_window = [60.0, 62.0]",
        );
        let mut after = before.clone();
        after["simulation"]["t_end"] = toml::Value::Float(10.0);
        after["simulation"]["steady_state_from"] = toml::Value::Float(30.0);
        after["simulation"]["dt"] = toml::Value::Float(3e-3);
        after["simulation"]["record_interval"] = toml::Value::Float(0.01);
        follow_horizon(
            &before,
            &mut after,
            &[
                "simulation.t_end",
                "simulation.steady_state_from",
                "simulation.dt",
                "simulation.record_interval",
            ],
        );
        assert_eq!(get(&after, "steady_state_from").as_float(), Some(30.0));
        assert_eq!(get(&after, "record_interval").as_float(), Some(0.01));
        // ... while the window not set follows the horizon.
        assert_ne!(get(&after, "detail_window"), get(&before, "detail_window"));
    }

    #[test]
    fn a_record_interval_off_the_new_step_takes_the_nearest_whole_number_of_steps() {
        let before = simulation("t_end = 30.0\ndt = 1e-4\nrecord_interval = 0.01");
        let mut after = before.clone();
        after["simulation"]["dt"] = toml::Value::Float(3e-3);
        follow_horizon(&before, &mut after, &["simulation.dt"]);
        assert_eq!(get(&after, "record_interval").as_float(), Some(3.0 * 3e-3));
        let mut after = before.clone();
        after["simulation"]["dt"] = toml::Value::Float(0.05);
        follow_horizon(&before, &mut after, &["simulation.dt"]);
        assert_eq!(get(&after, "record_interval").as_float(), Some(0.05));
    }
}
