//! Runs the paper's six simulations at a chosen step and prints their key metrics.
//!
//! `cargo run --release -p mecanum-sim --example paper_metrics -- 1e-3`

use mecanum_sim::{RunSettings, Scenario, run_scenario_with};

fn main() {
    let dt: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1e-3);
    for file in [
        "scenarios/paper-nominal.toml",
        "scenarios/paper-disturbed.toml",
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(file);
        let scenario = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let settings = RunSettings {
            dt,
            ..RunSettings::from_scenario(&scenario)
        };
        for kind in scenario.controller_ids() {
            match run_scenario_with(&scenario, kind, &settings) {
                Ok(r) => {
                    let m = &r.metrics;
                    println!(
                        "{:9} {:7} ss_rmse {:.3e} rmse {:.3} settle {} s margin {:.4?} max|tau| {:.2} tv {:.1} wall {:.3}s",
                        scenario.name,
                        kind.name(),
                        m.overall.ss_rmse,
                        m.overall.rmse,
                        mecanum_sim::simulation::metric_columns::Style::Time
                            .format(m.overall.settle_time),
                        m.axes.map(|a| a.bound_margin),
                        m.torque.max_abs_tau,
                        m.torque.chattering_tv_rate,
                        m.wall_time_s
                    );
                }
                Err(f) => println!("{:9} {:7} FAILED: {}", scenario.name, kind.name(), f.error),
            }
        }
    }
}
