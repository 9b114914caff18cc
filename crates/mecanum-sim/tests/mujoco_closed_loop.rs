//! The controllers on the MuJoCo plant through the library: continuous mode
//! is the sampled loop at `Ts = dt` with an exact sensor (docs/mujoco.md,
//! "How the runner steps it"), and a run's trace reads MuJoCo's state.
#![cfg(feature = "mujoco")]

use std::path::Path;

use mecanum_sim::{ControllerId, RunSettings, Scenario, run_scenario_with};

fn scenario() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/mujoco/nominal.toml");
    Scenario::load(&path).unwrap()
}

#[test]
fn continuous_mode_is_the_sampled_loop_at_the_plant_step() {
    let sampled = scenario();
    assert!(
        sampled.sensor.is_none(),
        "the shipped file samples with an exact sensor"
    );
    let mut continuous = sampled.clone();
    continuous.sampling = None;
    for id in [ControllerId::FxafcG, ControllerId::Stsmc] {
        let run = |s: &Scenario| {
            let mut settings = RunSettings::from_scenario(s);
            settings.t_end = 2.0;
            run_scenario_with(s, id, &settings).unwrap()
        };
        let (a, b) = (run(&sampled), run(&continuous));
        assert_eq!(a.trace.len(), b.trace.len());
        assert!(a.trace.len() > 100, "{}", a.trace.len());
        for (x, y) in a.trace.iter().zip(&b.trace) {
            assert_eq!(x.pose, y.pose, "{id} at t = {}", x.t);
            assert_eq!(x.torque, y.torque, "{id} at t = {}", x.t);
        }
        // The robot moved towards the reference, 5 m ahead of it.
        let last = b.trace.last().unwrap();
        assert!(last.pose[0] > 0.1, "{id}: {:?}", last.pose);
    }
}

/// The grip is measured from MuJoCo's contacts: every wheel's traction
/// ratio stays within the friction cone (up to the solver's tolerance), the
/// sliding speeds are reported, and a slipperier floor is at its limit more
/// often.
#[test]
fn the_grip_is_measured_from_the_contacts() {
    let grip = |mu: f64| {
        let mut s = scenario();
        s.plant.floor_friction = mu;
        let mut settings = RunSettings::from_scenario(&s);
        settings.t_end = 2.0;
        run_scenario_with(&s, ControllerId::Stsmc, &settings).unwrap()
    };
    let dry = grip(0.8);
    let g = dry.metrics.grip;
    assert!(
        g.peak_traction_ratio > 0.5 && g.peak_traction_ratio < 1.0 + 1e-6,
        "{g:?}"
    );
    assert!(g.peak_slip_speed.is_some_and(|v| v > 0.0), "{g:?}");
    for row in &dry.trace {
        assert!(
            row.traction_ratio
                .iter()
                .all(|k| (0.0..1.0 + 1e-6).contains(k)),
            "{row:?}"
        );
    }
    let slippery = grip(0.3).metrics.grip;
    assert!(
        slippery.grip_limited_fraction > g.grip_limited_fraction,
        "{slippery:?} against {g:?}"
    );
}
