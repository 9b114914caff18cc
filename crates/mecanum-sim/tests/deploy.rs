//! The deploy configurations (`scenarios/deploy/`): FXAFC-G and STSMC tuned
//! for a noisy 1 kHz sensor. Under the shipped sensor their torques stay
//! off the limit and chatter two orders of magnitude less than the paper's
//! FXAFC-G; under low noise FXAFC-G's barely move; without noise both keep
//! the funnel, settle and track. docs/results.md has the sweeps' figures.

use mecanum_sim::simulation::runner::run_scenario;
use mecanum_sim::studies::bench::shipped;
use mecanum_sim::{ControllerId, Metrics, Scenario};

/// 30 s at dt = 1e-3, the torque window after 20 s.
fn thirty_seconds(name: &str) -> Scenario {
    shipped(name)
        .with_overrides([
            ("simulation.t_end", toml::Value::Float(30.0)),
            ("simulation.dt", toml::Value::Float(1e-3)),
            (
                "simulation.detail_window",
                toml::Value::Array(vec![toml::Value::Float(20.0), toml::Value::Float(20.5)]),
            ),
        ])
        .unwrap()
}

fn metrics(s: &Scenario, id: ControllerId) -> Metrics {
    run_scenario(s, id).unwrap().metrics
}

#[test]
fn under_the_shipped_sensor_the_deploy_torques_stay_off_the_limit() {
    let paper = metrics(
        &thirty_seconds("paper-disturbed-1khz.toml"),
        ControllerId::FxafcG,
    );
    let deploy = thirty_seconds("deploy/disturbed-1khz.toml");
    for id in [ControllerId::FxafcG, ControllerId::Stsmc] {
        let m = metrics(&deploy, id);
        assert!(m.overall.prescribed_funnel_kept, "{id}");
        assert!(
            m.torque.chattering_tv_rate < 1e3,
            "{id}: TV rate {} N m/s",
            m.torque.chattering_tv_rate
        );
        assert!(
            m.torque.ss_sat_fraction < 0.05,
            "{id}: {}",
            m.torque.ss_sat_fraction
        );
        assert!(
            m.torque.chattering_tv_rate < paper.torque.chattering_tv_rate / 20.0,
            "{id}: {} against the paper's FXAFC-G {}",
            m.torque.chattering_tv_rate,
            paper.torque.chattering_tv_rate
        );
    }
    assert!(
        paper.torque.ss_sat_fraction > 0.9,
        "{}",
        paper.torque.ss_sat_fraction
    );
}

#[test]
fn under_low_pose_noise_the_deploy_fxafc_g_barely_moves_its_torques() {
    let mut s = thirty_seconds("deploy/disturbed-1khz.toml");
    let sensor = s.sensor.as_mut().unwrap();
    sensor.pose_noise = [1e-5; 3];
    sensor.velocity_noise = [0.0; 3];
    let m = metrics(&s, ControllerId::FxafcG);
    assert!(
        m.torque.chattering_tv_rate < 100.0,
        "TV rate {} N m/s",
        m.torque.chattering_tv_rate
    );
}

#[test]
fn without_noise_the_deploy_configurations_keep_the_funnel_settle_and_track() {
    for name in ["deploy/nominal.toml", "deploy/disturbed.toml"] {
        let s = shipped(name)
            .with_overrides([("simulation.t_end", toml::Value::Float(30.0))])
            .unwrap();
        for id in [ControllerId::FxafcG, ControllerId::Stsmc] {
            let m = metrics(&s, id).overall;
            assert!(m.prescribed_funnel_kept, "{name} {id}");
            assert!(
                m.settle_time.unwrap() < 7.8,
                "{name} {id}: {:?}",
                m.settle_time
            );
            assert!(m.ss_rmse < 1e-4, "{name} {id}: ss_rmse {}", m.ss_rmse);
        }
    }
}
