//! Sampled-data mode against continuous mode, seeded noise end to end, and
//! the chattering claim at 1 kHz.

use mecanum_sim::simulation::runner::Sampling;
use mecanum_sim::simulation::sensor::SensorSettings;
use mecanum_sim::studies::bench::shipped as scenario;
use mecanum_sim::{ControllerId, Metrics, RunSettings, Scenario, run_scenario_with};

/// 30 s (10 s of steady state), plant step 1e-4, sampled at `rate` (None: continuous).
fn run(s: &Scenario, kind: ControllerId, rate: Option<f64>) -> Metrics {
    let settings = RunSettings {
        dt: 1e-4,
        t_end: 30.0,
        record_interval: 1.0,
        detail_window: None,
        sampling: rate.map(|r| Sampling {
            period: 1.0 / r,
            sensor: SensorSettings::default(),
        }),
        ..RunSettings::from_scenario(s)
    };
    run_scenario_with(s, kind, &settings)
        .unwrap_or_else(|f| panic!("{}", f.error))
        .metrics
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn sampled_mode_converges_to_continuous_mode() {
    let s = scenario("paper-nominal.toml");
    for kind in [ControllerId::FxafcG, ControllerId::Stsmc] {
        let continuous = run(&s, kind, None);
        let slow = run(&s, kind, Some(1e3));
        let fast = run(&s, kind, Some(1e4));
        let name = kind.name();
        // Stated tolerance at 10 kHz: RMSE within 1e-4 relative, settle time
        // within one sample period, steady-state RMSE within 1 % (FXAFC-G) or
        // 1e-8 absolute (STSMC, whose ss error falls as Ts^2 towards 1.4e-9).
        assert!(
            relative(fast.overall.rmse, continuous.overall.rmse) < 1e-4,
            "{name}: rmse {} vs {}",
            fast.overall.rmse,
            continuous.overall.rmse
        );
        let settle = |m: &Metrics| m.overall.settle_time.unwrap();
        assert!(
            (settle(&fast) - settle(&continuous)).abs() <= 1e-4 + 1e-12,
            "{name}"
        );
        let ss = |m: &Metrics| m.overall.ss_rmse;
        match kind {
            ControllerId::Stsmc => {
                assert!(
                    (ss(&fast) - ss(&continuous)).abs() < 1e-8,
                    "{name}: {}",
                    ss(&fast)
                );
                // The sampling error shrinks with the rate.
                assert!(
                    (ss(&slow) - ss(&continuous)).abs()
                        > 10.0 * (ss(&fast) - ss(&continuous)).abs(),
                    "{name}: {} {} {}",
                    ss(&slow),
                    ss(&fast),
                    ss(&continuous)
                );
            }
            _ => assert!(
                relative(ss(&fast), ss(&continuous)) < 0.01,
                "{name}: {} vs {}",
                ss(&fast),
                ss(&continuous)
            ),
        }
    }
}

#[test]
fn stsmc_chatters_at_1_khz_and_fxafc_g_does_not() {
    let s = scenario("paper-nominal.toml");
    let tv = |kind| run(&s, kind, Some(1e3)).torque.chattering_tv_rate;
    let (g, st) = (tv(ControllerId::FxafcG), tv(ControllerId::Stsmc));
    // In continuous mode the two are within 10 % (claim 5 fails there); sampled
    // at 1 kHz the discrete super-twisting switches every sample.
    assert!(st > 10.0 * g, "STSMC {st} vs FXAFC-G {g}");
}

#[test]
fn seeded_noise_gives_identical_runs() {
    let mut s = scenario("paper-disturbed-1khz.toml");
    s.simulation.t_end = 2.0;
    s.simulation.detail_window = None;
    let trace = |s: &Scenario| {
        let r = run_scenario_with(s, ControllerId::FxafcG, &RunSettings::from_scenario(s))
            .unwrap_or_else(|f| panic!("{}", f.error));
        let mut bits = Vec::new();
        for row in &r.trace {
            bits.extend(
                row.pose
                    .iter()
                    .chain(&row.torque)
                    .chain(&row.command)
                    .map(|v| v.to_bits()),
            );
        }
        bits
    };
    let a = trace(&s);
    assert_eq!(a, trace(&s));
    s.sensor.as_mut().unwrap().seed += 1;
    assert_ne!(a, trace(&s));
}

#[test]
fn lagging_drive_smooths_the_torque() {
    let mut s = scenario("paper-nominal-1khz.toml");
    s.sensor = None;
    let kind = ControllerId::Stsmc;
    let ideal = run(&s, kind, Some(1e3));
    s.actuator.time_constant = 0.02;
    let lagged = run(&s, kind, Some(1e3));
    // A 20 ms lag low-passes the sample-to-sample switching of the command.
    assert!(
        lagged.torque.chattering_tv_rate < 0.5 * ideal.torque.chattering_tv_rate,
        "{} vs {}",
        lagged.torque.chattering_tv_rate,
        ideal.torque.chattering_tv_rate
    );
    assert!(lagged.torque.max_abs_tau <= s.actuator.torque_limit);
}

#[test]
fn mismatch_changes_only_the_plant() {
    let mut s = scenario("paper-nominal.toml");
    s.mismatch.mass = 1.2;
    s.mismatch.friction = 1.5;
    let plant = s.plant();
    assert!((plant.model.parameters.mass - 1.2 * s.robot.mass).abs() < 1e-12);
    assert!((plant.friction.base[0] - 1.5 * s.friction.base[0]).abs() < 1e-12);
    assert_eq!(s.robot_model().parameters.mass, s.robot.mass);
    let Some(mecanum_sim::ControllerSpec::Stsmc(stsmc)) = s.controllers.get(ControllerId::Stsmc)
    else {
        panic!("the scenario configures STSMC")
    };
    assert_eq!(stsmc.nominal_friction[0], s.friction.base[0]);
}
