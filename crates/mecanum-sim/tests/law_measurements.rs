//! What the FXAFC family's law reads in place of the raw measurements: the
//! complementary pose filter (`[controllers.fxafc-g.pose_filter]`) and the
//! observer's velocity (`law_velocity = "observer"`). Off, nothing changes
//! (the paper's runs are tested bit for bit elsewhere); on, the noise of
//! the channel no longer reaches the torques at once, the torques chatter
//! far less under 10 micrometres of pose noise, and the noise-free run still
//! keeps the funnel and settles.

use mecanum_control::{FxafcParameters, LawVelocity, PoseFilter, StsmcParameters};
use mecanum_sim::simulation::runner::run_scenario;
use mecanum_sim::studies::bench::shipped;
use mecanum_sim::studies::noise_gain::{Channel, noise_gains};
use mecanum_sim::{ControllerId, ControllerSpec, Scenario};

/// FXAFC-G's table of `scenario`.
fn fxafc_g(scenario: &mut Scenario) -> &mut FxafcParameters {
    scenario
        .controllers
        .get_mut(ControllerId::FxafcG)
        .and_then(ControllerSpec::parameters_mut)
        .unwrap()
}

/// `scenario` with FXAFC-G's pose filter set to `filter`.
fn with_filter(mut scenario: Scenario, filter: Option<PoseFilter>) -> Scenario {
    let g = fxafc_g(&mut scenario);
    g.pose_filter = filter;
    scenario
}

const FILTER: Option<PoseFilter> = Some(PoseFilter {
    bandwidth: 20.0,
    velocity: LawVelocity::Measured,
});

/// The shipped 1 kHz disturbed scenario over 30 s, the torque window after 20 s.
fn thirty_seconds() -> Scenario {
    shipped("paper-disturbed-1khz.toml")
        .with_overrides([
            ("simulation.t_end", toml::Value::Float(30.0)),
            (
                "simulation.detail_window",
                toml::Value::Array(vec![toml::Value::Float(20.0), toml::Value::Float(20.5)]),
            ),
        ])
        .unwrap()
}

/// The 1 kHz disturbed scenario over 30 s with pose noise 1e-5 and an exact velocity.
fn low_noise() -> Scenario {
    let mut s = thirty_seconds();
    let sensor = s.sensor.as_mut().unwrap();
    sensor.pose_noise = [1e-5; 3];
    sensor.velocity_noise = [0.0; 3];
    s
}

#[test]
fn the_filter_takes_pose_noise_out_of_the_direct_path() {
    let gains = |s: &Scenario| noise_gains(s, ControllerId::FxafcG).unwrap();
    let (raw, filtered) = (
        gains(&low_noise()),
        gains(&with_filter(low_noise(), FILTER)),
    );
    for axis in 0..3 {
        assert_eq!(filtered[axis].direct, 0.0, "{:?}", filtered[axis]);
        // What one noise sample does within a sample, at most: now only
        // through the filter's L T share of it.
        let before = raw[axis].direct.max(raw[axis].after_one_sample);
        assert!(
            filtered[axis].after_one_sample < before / 20.0,
            "{:?} against {:?}",
            filtered[axis],
            raw[axis]
        );
    }
    // The velocity channels are untouched.
    assert_eq!(filtered[3].direct, raw[3].direct);
}

#[test]
fn under_low_pose_noise_the_torques_chatter_far_less() {
    let tv = |s: &Scenario| {
        run_scenario(s, ControllerId::FxafcG)
            .unwrap()
            .metrics
            .torque
            .chattering_tv_rate
    };
    let (raw, filtered) = (tv(&low_noise()), tv(&with_filter(low_noise(), FILTER)));
    assert!(
        filtered < raw / 20.0,
        "TV rate {filtered} N m/s with the filter, {raw} without"
    );
}

#[test]
fn without_noise_the_filtered_controller_keeps_the_funnel_and_settles() {
    let s = shipped("paper-nominal.toml")
        .with_overrides([("simulation.dt", toml::Value::Float(1e-3))])
        .unwrap();
    let r = run_scenario(&with_filter(s, FILTER), ControllerId::FxafcG).unwrap();
    let m = &r.metrics.overall;
    assert!(m.prescribed_funnel_kept);
    assert!(m.settle_time.unwrap() < 7.8, "{:?}", m.settle_time);
    assert!(m.ss_rmse < 1e-4, "{}", m.ss_rmse);
}

#[test]
fn a_bad_bandwidth_is_refused_at_its_key() {
    let text = mecanum_sim::studies::bench::shipped_text("paper-nominal.toml").replace(
        "[controllers.fxafc-g.gains]",
        "[controllers.fxafc-g.pose_filter]\nbandwidth = 0.0\n\n[controllers.fxafc-g.gains]",
    );
    let e = Scenario::from_toml(&text, "s.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("controllers.fxafc-g.pose_filter.bandwidth"),
        "{e}"
    );
}

#[test]
fn with_the_observers_velocity_velocity_noise_no_longer_reaches_the_torques_at_once() {
    let mut s = low_noise();
    let raw = noise_gains(&s, ControllerId::FxafcG).unwrap();
    let g = fxafc_g(&mut s);
    g.law_velocity = LawVelocity::Observer;
    let observed = noise_gains(&s, ControllerId::FxafcG).unwrap();
    for axis in 3..6 {
        assert!(raw[axis].direct > 0.0);
        assert_eq!(observed[axis].direct, 0.0, "{:?}", observed[axis]);
    }
    // The pose channels are untouched at once.
    assert_eq!(observed[0].direct, raw[0].direct);
    // And without noise the run keeps the funnel and settles.
    let nominal = shipped("paper-nominal.toml")
        .with_overrides([("simulation.dt", toml::Value::Float(1e-3))])
        .unwrap();
    let mut nominal = with_filter(nominal, None);
    let g = fxafc_g(&mut nominal);
    g.law_velocity = LawVelocity::Observer;
    let m = run_scenario(&nominal, ControllerId::FxafcG)
        .unwrap()
        .metrics
        .overall;
    assert!(
        m.prescribed_funnel_kept && m.settle_time.unwrap() < 7.8,
        "{m:?}"
    );
}

#[test]
fn stsmc_reading_filtered_measurements_chatters_far_less_under_the_shipped_sensor() {
    let shipped_sensor = thirty_seconds();
    let mut observed = shipped_sensor.clone();
    let p: &mut StsmcParameters = observed
        .controllers
        .get_mut(ControllerId::Stsmc)
        .and_then(ControllerSpec::parameters_mut)
        .unwrap();
    p.law_velocity = LawVelocity::Observer;
    p.pose_filter = FILTER;
    let gains = noise_gains(&observed, ControllerId::Stsmc).unwrap();
    // Every channel but the heading leaves the law at once; the heading
    // still reaches the torques through the input map (17), which the
    // closed loop evaluates at the measured heading.
    for g in gains.iter().filter(|g| g.channel != Channel::Pose(2)) {
        assert_eq!(g.direct, 0.0, "{g:?}");
    }
    let run = |s: &Scenario| run_scenario(s, ControllerId::Stsmc).unwrap().metrics;
    let (raw, better) = (run(&shipped_sensor), run(&observed));
    let (a, b) = (
        raw.torque.chattering_tv_rate,
        better.torque.chattering_tv_rate,
    );
    assert!(
        b < a / 10.0,
        "TV rate {b} N m/s reading the filters, {a} reading the sensor"
    );
    assert!(better.overall.prescribed_funnel_kept);
}

/// The shipped 1 kHz sensor (pose 1 mm, velocity 1 cm/s) over 30 s, FXAFC-G
/// reading the observer's velocity and a pose filter at 2 rad/s that
/// integrates `velocity`.
fn shipped_sensor_with_filter_on(velocity: LawVelocity) -> Scenario {
    let mut s = thirty_seconds();
    let g = fxafc_g(&mut s);
    g.law_velocity = LawVelocity::Observer;
    g.pose_filter = Some(PoseFilter {
        bandwidth: 2.0,
        velocity,
    });
    s
}

#[test]
fn a_filter_integrating_the_observers_velocity_passes_on_less_velocity_noise() {
    let measured = shipped_sensor_with_filter_on(LawVelocity::Measured);
    let observed = shipped_sensor_with_filter_on(LawVelocity::Observer);
    let (a, b) = (
        noise_gains(&measured, ControllerId::FxafcG).unwrap(),
        noise_gains(&observed, ControllerId::FxafcG).unwrap(),
    );
    // One velocity noise sample moves the filter's pose by T v at once when
    // it integrates the measurement; through the observer, a share of it.
    for axis in 3..6 {
        assert!(
            b[axis].after_one_sample < a[axis].after_one_sample / 5.0,
            "{:?} against {:?}",
            b[axis],
            a[axis]
        );
    }
    let run = |s: &Scenario| run_scenario(s, ControllerId::FxafcG).unwrap().metrics;
    let (before, after) = (run(&measured), run(&observed));
    assert!(
        after.torque.chattering_tv_rate < before.torque.chattering_tv_rate / 2.0,
        "TV rate {} N m/s integrating the observer's velocity, {} the sensor's",
        after.torque.chattering_tv_rate,
        before.torque.chattering_tv_rate
    );
    assert!(after.overall.prescribed_funnel_kept);
    assert!(after.torque.ss_sat_fraction < before.torque.ss_sat_fraction);
}
