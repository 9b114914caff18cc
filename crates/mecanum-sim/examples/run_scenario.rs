//! A scenario run from the library: load a scenario file, change what you
//! like, run one of its controllers, read the response and its metrics.
//!
//! `cargo run --release -p mecanum-sim --example run_scenario`

use mecanum_sim::{ControllerId, RunSettings, Scenario, run_scenario_with};

fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper-disturbed.toml"
    );
    let mut scenario = Scenario::load(std::path::Path::new(path)).unwrap_or_else(|e| panic!("{e}"));
    // Any field of the file is a field here; the settings of one run can differ too.
    scenario.robot.mass = 9.0;
    let settings = RunSettings {
        dt: 1e-3,
        t_end: 30.0,
        detail_window: None,
        ..RunSettings::from_scenario(&scenario)
    };
    let response = match run_scenario_with(&scenario, ControllerId::FxafcG, &settings) {
        Ok(r) => r,
        Err(failure) => panic!(
            "{} (its partial trace has {} rows)",
            failure.error,
            failure.partial.trace.len()
        ),
    };
    let m = &response.metrics;
    println!(
        "{} on {}: {} trace rows",
        response.controller,
        response.scenario,
        response.trace.len()
    );
    println!(
        "  steady-state RMSE  {:.3e} (t >= {} s)",
        m.overall.ss_rmse, settings.steady_state_from
    );
    // `never` if it does not settle (the tables' style for a time).
    let settle = mecanum_sim::simulation::metric_columns::Style::Time.format(m.overall.settle_time);
    println!("  settle time        {settle} s");
    println!(
        "  max |tau| applied  {:.2} N m, commanded {:.3e} N m",
        m.torque.max_abs_tau, m.torque.max_abs_tau_cmd
    );
    let last = response.trace.last().expect("rows");
    println!(
        "  at t = {} s: pose {:?}, error {:?}",
        last.t, last.pose, last.error
    );
    // The metrics serialise as one entry of metrics.json.
    println!("{}", serde_json::to_string_pretty(&m.overall).unwrap());
}
