//! `identify` recovers the parameters of the project's own plants, where
//! the truth is known: the plant's `[mismatch]` against the base scenario.

use std::path::PathBuf;

use mecanum_sim::files::motion_log::MotionLog;
use mecanum_sim::studies::identify::equations::Balance;
use mecanum_sim::studies::identify::parameter::Parameter;
use mecanum_sim::studies::identify::{Identification, IdentifyError, IdentifyOptions, identify};
use mecanum_sim::{ControllerId, Scenario, run_scenario};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

fn scenarios() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

/// The plant's truth: the base scenario's robot scaled by `[mismatch]`.
const MASS: f64 = 8.0 * 1.25;
const YAW_INERTIA: f64 = 0.1 * 0.8;
const WHEEL_INERTIA: f64 = 0.2 * 1.1;
const FRICTION: [f64; 4] = [0.3 * 1.3, 0.4 * 1.3, 0.35 * 1.3, 0.45 * 1.3];

/// A closed-loop log of STSMC on scenario A sampled at 1 kHz, the plant's
/// parameters scaled by `[mismatch]`, friction constant. With `noisy`, the
/// controller reads the shipped 1 kHz sensor (pose 1 mm, 1 mm, 2 mrad;
/// velocity 1 cm/s, 1 cm/s, 2 crad/s) and the logged poses and wheel
/// speeds carry that noise too (the wheels the velocity noise over `r`).
fn log(t_end: f64, noisy: bool, wheels: bool, seed: u64) -> (MotionLog, Scenario) {
    let sensor = if noisy {
        "[sensor]\npose_noise = [1e-3, 1e-3, 2e-3]\nvelocity_noise = [1e-2, 1e-2, 2e-2]\nseed = 1\n"
    } else {
        ""
    };
    let text = format!(
        r#"extends = "deploy/nominal.toml"
name = "identify-truth"
[sampling]
rate = 1000.0
{sensor}
[simulation]
t_end = {t_end}
record_interval = 0.001
[friction]
base = [0.3, 0.4, 0.35, 0.45]
amplitude = [0.0, 0.0, 0.0, 0.0]
[mismatch]
mass = 1.25
yaw_inertia = 0.8
wheel_inertia = 1.1
friction = 1.3
"#
    );
    let file = scenarios().join("identify-truth.toml");
    let scenario = Scenario::from_toml(&text, &file.display().to_string()).unwrap();
    let response = run_scenario(&scenario, ControllerId::Stsmc)
        .map_err(|e| e.error.to_string())
        .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let scale = if noisy { 1.0 } else { 0.0 };
    let pose_noise = [1e-3 * scale, 1e-3 * scale, 2e-3 * scale];
    let wheel_noise = scale * 1e-2 / scenario.robot.wheel_radius;
    let mut normal = |s: f64| {
        if s > 0.0 {
            Normal::new(0.0, s).unwrap().sample(&mut rng)
        } else {
            0.0
        }
    };
    let mut log = MotionLog {
        file: "simulated".into(),
        times: Vec::new(),
        torques: Vec::new(),
        poses: Vec::new(),
        wheel_speeds: wheels.then(Vec::new),
    };
    for row in &response.trace {
        log.times.push(row.t);
        log.torques.push(row.torque);
        log.poses.push(core::array::from_fn(|a| {
            row.pose[a] + normal(pose_noise[a])
        }));
        if let Some(w) = log.wheel_speeds.as_mut() {
            w.push(core::array::from_fn(|i| {
                row.wheel_speeds[i] + normal(wheel_noise)
            }));
        }
    }
    (log, scenario)
}

fn estimate(fit: &Identification, p: Parameter) -> (f64, f64) {
    let e = fit.estimates.iter().find(|e| e.parameter == p).unwrap();
    (e.value, e.half_width.unwrap_or(0.0))
}

fn within(what: &str, value: f64, truth: f64, relative: f64) {
    assert!(
        (value - truth).abs() <= relative * truth.abs(),
        "{what}: {value} against the truth {truth} (more than {} % off)",
        100.0 * relative
    );
}

#[test]
fn an_exact_log_with_wheel_speeds_gives_every_parameter() {
    // The closed loop's friction couples the wheels' null-space mode, which
    // is enough, without noise, to separate m, Iz and I_M.
    let (log, scenario) = log(30.0, false, true, 1);
    let (fit, _) = identify(
        &[log],
        &scenario.robot,
        &scenario.friction,
        &IdentifyOptions::default(),
    )
    .unwrap();
    assert_eq!(fit.balance, Balance::Wheels);
    for (p, truth) in [
        (Parameter::Mass, MASS),
        (Parameter::YawInertia, YAW_INERTIA),
        (Parameter::WheelInertia, WHEEL_INERTIA),
    ]
    .into_iter()
    .chain((0..4).map(|i| (Parameter::Friction(i), FRICTION[i])))
    {
        let (value, half) = estimate(&fit, p);
        within(&p.name(), value, truth, 0.005);
        assert!(
            (value - truth).abs() <= 3.0 * half + 1e-6 * truth,
            "{p}: {value} +- {half}"
        );
    }
    // The identified model predicts the log; the base one does not.
    assert!(fit.prediction.identified.rms[0] < 0.01 * fit.prediction.base.rms[0]);
}

#[test]
fn noisy_poses_give_the_effective_inertias() {
    let (log, scenario) = log(30.0, true, false, 2);
    let (fit, _) = identify(
        &[log],
        &scenario.robot,
        &scenario.friction,
        &IdentifyOptions::default(),
    )
    .unwrap();
    assert_eq!(fit.balance, Balance::Chassis);
    let r2 = 0.05f64 * 0.05;
    let translation = MASS + 4.0 * WHEEL_INERTIA / r2;
    let rotation = YAW_INERTIA + 4.0 * WHEEL_INERTIA * 0.36 / r2;
    let eff = fit.effective;
    within("m + 4 I_M/r^2", eff.translation.value, translation, 0.02);
    assert!((eff.translation.value - translation).abs() <= eff.translation.half_width);
    // Scenario A turns the robot at most 0.32 rad/s: at this noise its 95 %
    // interval is about +-9 %, which holds the truth.
    assert!((eff.rotation.value - rotation).abs() <= eff.rotation.half_width);
    assert!(eff.rotation.half_width < 0.15 * rotation);
    // Poses alone do not see the wheels' null-space speed, through which
    // unequal friction pushes the chassis: the least-squares fit misses
    // each wheel's friction by up to 3 %, the output-error refinement,
    // which simulates that speed, does not (docs/model.md §15).
    let refinement = fit.refinement.as_ref().expect("a fit to poses is refined");
    assert!(refinement.rms_after < refinement.rms_before);
    for i in 0..4 {
        let (value, _) = estimate(&fit, Parameter::Friction(i));
        within(&format!("friction{}", i + 1), value, FRICTION[i], 0.02);
    }
    assert!(fit.prediction.identified.rms[0] < 0.1 * fit.prediction.base.rms[0]);
}

#[test]
fn noisy_wheel_speeds_give_friction_within_two_percent() {
    // Iz is 0.06 % of what the chassis turns with: at this noise the fit
    // cannot place it (its interval spans 0), so it is held too.
    let (log, scenario) = log(30.0, true, true, 3);
    let options = IdentifyOptions {
        fixed: vec![
            (Parameter::WheelInertia, Some(WHEEL_INERTIA)),
            (Parameter::YawInertia, Some(YAW_INERTIA)),
        ],
        ..IdentifyOptions::default()
    };
    let (fit, _) = identify(&[log], &scenario.robot, &scenario.friction, &options).unwrap();
    for i in 0..4 {
        let (value, _) = estimate(&fit, Parameter::Friction(i));
        within(&format!("friction{}", i + 1), value, FRICTION[i], 0.02);
    }
    within(
        "m + 4 I_M/r^2",
        fit.effective.translation.value,
        MASS + 4.0 * WHEEL_INERTIA / 0.0025,
        0.02,
    );
}

#[test]
fn a_closed_loop_log_with_noisy_wheel_speeds_gives_friction_and_the_wheel_inertia() {
    // The closed loop's friction couples a little of the null-space mode
    // (14 % of the wheel accelerations): with noise, I_M comes within 2 %,
    // and m, 2.8 % of the inertia the chassis moves with, is reported with
    // an interval of several kg: the precision such a log allows.
    let (log, scenario) = log(30.0, true, true, 4);
    let (fit, _) = identify(
        &[log],
        &scenario.robot,
        &scenario.friction,
        &IdentifyOptions::default(),
    )
    .unwrap();
    within(
        "wheel_inertia",
        estimate(&fit, Parameter::WheelInertia).0,
        WHEEL_INERTIA,
        0.02,
    );
    for i in 0..4 {
        within(
            &format!("friction{}", i + 1),
            estimate(&fit, Parameter::Friction(i)).0,
            FRICTION[i],
            0.005,
        );
    }
    let (_, mass_half) = estimate(&fit, Parameter::Mass);
    assert!(mass_half > 0.2 * MASS, "{mass_half}");
    let null_share = fit.logs[0].null_space_share.unwrap();
    assert!(null_share > 0.05 && null_share < 0.3, "{null_share}");
}

#[test]
fn a_log_that_never_turns_does_not_determine_the_yaw_inertia() {
    let (mut log, scenario) = log(10.0, false, false, 5);
    // The same torques on every wheel pair drive straight; here the log's
    // heading is held and its torques symmetrised, so nothing turns.
    for (q, tau) in log.poses.iter_mut().zip(log.torques.iter_mut()) {
        q[2] = 0.0;
        let (a, b) = ((tau[0] + tau[2]) / 2.0, (tau[1] + tau[3]) / 2.0);
        *tau = [a, b, a, b];
    }
    let e = identify(
        &[log],
        &scenario.robot,
        &scenario.friction,
        &IdentifyOptions::default(),
    )
    .unwrap_err();
    match e {
        IdentifyError::Undetermined { parameter, ref why } => {
            assert_eq!(parameter, Parameter::YawInertia, "{why}");
            assert!(why.contains("turned at most"), "{why}");
        }
        e => panic!("{e}"),
    }
}

/// The excitation of the base scenario replayed on the truth's plant at
/// 1 kHz, its poses and wheel speeds with the shipped sensor's noise.
fn excite_log(noisy: bool, seed: u64) -> (MotionLog, Scenario) {
    use mecanum_sim::files::torque_log::TorqueLog;
    use mecanum_sim::studies::excitation::{ExcitationSpec, excite};
    use mecanum_sim::studies::identify::equations::ChassisModel;
    let (_, truth) = log(1.0, false, false, 0);
    let base = Scenario::load(&scenarios().join("deploy/nominal.toml")).unwrap();
    let spec = ExcitationSpec::new(base.actuator.torque_limit);
    let e = excite(&spec, &base.robot, &base.friction, ChassisModel::WheelSpace).unwrap();
    let torques = TorqueLog {
        times: e.times.clone(),
        torques: e.torques.clone(),
    };
    let rows = mecanum_sim::studies::replay::replay(
        &truth.plant(),
        &torques,
        1e-4,
        truth.actuator.torque_limit,
        10,
        mecanum_control::nalgebra::Vector3::zeros(),
    )
    .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let scale = if noisy { 1.0 } else { 0.0 };
    let mut normal = |s: f64| {
        if s > 0.0 {
            Normal::new(0.0, s).unwrap().sample(&mut rng)
        } else {
            0.0
        }
    };
    let pose_noise = [1e-3 * scale, 1e-3 * scale, 2e-3 * scale];
    let wheel_noise = scale * 1e-2 / base.robot.wheel_radius;
    let log = MotionLog {
        file: "excite".into(),
        times: rows.iter().map(|r| r.t).collect(),
        torques: rows.iter().map(|r| r.torque).collect(),
        poses: rows
            .iter()
            .map(|r| core::array::from_fn(|a| r.values[a] + normal(pose_noise[a])))
            .collect(),
        wheel_speeds: Some(
            rows.iter()
                .map(|r| core::array::from_fn(|i| r.values[6 + i] + normal(wheel_noise)))
                .collect(),
        ),
    };
    (log, base)
}

#[test]
fn an_excite_log_with_noisy_wheel_speeds_separates_mass_and_wheel_inertia() {
    let (log, base) = excite_log(true, 7);
    let (fit, _) = identify(
        &[log],
        &base.robot,
        &base.friction,
        &IdentifyOptions::default(),
    )
    .unwrap();
    assert_eq!(fit.balance, Balance::Wheels);
    // The null-space mode carries I_M alone; m is then the difference of
    // two large numbers, and comes within about 1 %.
    for (p, truth, relative) in [
        (Parameter::Mass, MASS, 0.02),
        (Parameter::WheelInertia, WHEEL_INERTIA, 0.002),
    ] {
        let (value, half) = estimate(&fit, p);
        within(&p.name(), value, truth, relative);
        assert!((value - truth).abs() <= half, "{p}: {value} +- {half}");
    }
    for i in 0..4 {
        within(
            &format!("friction{}", i + 1),
            estimate(&fit, Parameter::Friction(i)).0,
            FRICTION[i],
            0.005,
        );
    }
    // Iz is 0.06 % of what the chassis turns with: its interval, about
    // +-0.13 kg m^2 at this noise, holds the truth and says it is not
    // separable from the wheels' share (docs/model.md §15).
    let (value, half) = estimate(&fit, Parameter::YawInertia);
    assert!(
        (value - YAW_INERTIA).abs() <= half,
        "yaw_inertia: {value} +- {half}"
    );
    assert!(half > 0.5 * YAW_INERTIA, "{half}");
}

/// A prior on the yaw inertia (a CAD value, say) narrows the mass an
/// `excite` log with noisy wheel speeds gives: `I_t` then fixes `I_M`
/// through `I_t - Iz`, and `m_t` the mass. A
/// prior far from the log's own value pulls the estimate to it, as the
/// log cannot tell; priors on held parameters, with a mean outside the
/// physical range, or given twice are refused by name.
#[test]
fn a_prior_on_the_yaw_inertia_separates_the_mass() {
    use mecanum_sim::studies::identify::parameter::Prior;
    let (log, scenario) = excite_log(true, 5);
    let fit_with = |priors: Vec<(Parameter, Prior)>, fixed: Vec<(Parameter, Option<f64>)>| {
        identify(
            std::slice::from_ref(&log),
            &scenario.robot,
            &scenario.friction,
            &IdentifyOptions {
                priors,
                fixed,
                ..IdentifyOptions::default()
            },
        )
        .map(|(fit, _)| fit)
    };
    let prior = |mean: f64, half_width: f64| Prior { mean, half_width };
    let alone = fit_with(vec![], vec![]).unwrap();
    let known = fit_with(
        vec![(Parameter::YawInertia, prior(YAW_INERTIA, 0.02))],
        vec![],
    )
    .unwrap();
    let (mass_alone, half_alone) = estimate(&alone, Parameter::Mass);
    let (mass, half) = estimate(&known, Parameter::Mass);
    assert!(half < 0.8 * half_alone, "{half} against {half_alone} alone");
    within("mass", mass, MASS, 0.03);
    assert!((mass - MASS).abs() <= half, "{mass} +- {half}");
    assert!((mass_alone - MASS).abs() <= half_alone);
    // The prior's own parameter: the two Gaussians' product, whose
    // precision is the sum of theirs.
    let (_, yaw_alone) = estimate(&alone, Parameter::YawInertia);
    let (yaw, yaw_half) = estimate(&known, Parameter::YawInertia);
    let product = (yaw_alone.powi(-2) + 0.02f64.powi(-2)).powf(-0.5);
    assert!(
        (yaw_half - product).abs() <= 1e-9 * product,
        "{yaw_half} against {product}"
    );
    assert!((yaw - YAW_INERTIA).abs() <= yaw_half, "{yaw} +- {yaw_half}");
    assert!(
        known
            .notes
            .iter()
            .any(|n| n.contains("combines the log with the priors"))
    );
    // A wrong prior the log cannot check moves the estimate to it.
    let wrong = fit_with(vec![(Parameter::YawInertia, prior(0.2, 0.001))], vec![]).unwrap();
    assert!((estimate(&wrong, Parameter::YawInertia).0 - 0.2).abs() < 0.001);

    for (priors, fixed, words) in [
        (
            vec![(Parameter::WheelInertia, prior(0.2, 0.01))],
            vec![(Parameter::WheelInertia, None)],
            "is held",
        ),
        (
            vec![(Parameter::Mass, prior(-1.0, 0.5))],
            vec![],
            "physical range",
        ),
        (
            vec![
                (Parameter::Mass, prior(9.0, 0.5)),
                (Parameter::Mass, prior(8.0, 0.5)),
            ],
            vec![],
            "given twice",
        ),
    ] {
        let e = fit_with(priors, fixed).unwrap_err();
        assert!(matches!(e, IdentifyError::BadPrior { .. }), "{e}");
        assert!(e.to_string().contains(words), "{e}");
    }
}
