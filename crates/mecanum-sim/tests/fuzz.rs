//! Property ("fuzz") tests of the two input surfaces: the scenario parser
//! (arbitrary bytes and mutated valid files: never a panic) and one
//! controller step (arbitrary finite measurements and states: never a panic;
//! a finite command or a typed error).
//!
//! Seeded and short in the test suite. For a long run:
//! `MECANUM_FUZZ_CASES=200000 MECANUM_FUZZ_SEED=7 cargo test --release -p mecanum-sim --test fuzz -- --nocapture`.

use mecanum_control::{ControlEvaluation, Controller, Measurement, Reference, ReferenceSample};
use mecanum_sim::studies::bench::{beyond_disturbed, shipped_text};
use mecanum_sim::{RunSettings, Scenario, run_scenario_with};
use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn config(default_cases: u32) -> Config {
    let cases = std::env::var("MECANUM_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default_cases);
    let seed = std::env::var("MECANUM_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20261212);
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Byte offsets of every number in the paper scenario's text (values, not comments).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        let bytes = code.as_bytes();
        let mut i = 0;
        while i < bytes.len() {
            let starts = (bytes[i].is_ascii_digit() || bytes[i] == b'-')
                && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric() && bytes[i - 1] != b'_');
            if starts {
                let j = (i + 1..bytes.len())
                    .find(|&j| {
                        !(bytes[j].is_ascii_alphanumeric() || bytes[j] == b'.' || bytes[j] == b'-')
                    })
                    .unwrap_or(bytes.len());
                if code[i..j].parse::<f64>().is_ok() {
                    spans.push((offset + i, offset + j));
                }
                i = j;
            } else {
                i += 1;
            }
        }
        offset += line.len();
    }
    spans
}

const REPLACEMENTS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "+inf",
    "0",
    "-0.0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "1e400",
    "\"x\"",
    "[]",
    "{}",
    "true",
    "3",
    "0.5",
    "1000000000",
    "-7",
    "2e-9",
];

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn parser_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = Scenario::from_toml(&text, "fuzz.toml");
    }

    #[test]
    fn parser_never_panics_on_mutated_scenarios(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), 0..REPLACEMENTS.len(), -1e6f64..1e6), 1..4),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
    ) {
        let paper_disturbed = shipped_text("paper-disturbed.toml");
        let spans = number_spans(&paper_disturbed);
        prop_assert!(spans.len() > 50);
        let mut chosen: Vec<(usize, usize, String)> = edits
            .iter()
            .map(|(index, r, random)| {
                let (a, b) = spans[index.index(spans.len())];
                let replacement = if *r == 0 { format!("{random}") } else { REPLACEMENTS[*r].to_string() };
                (a, b, replacement)
            })
            .collect();
        chosen.sort_by_key(|c| std::cmp::Reverse(c.0));
        chosen.dedup_by_key(|c| c.0);
        let mut text = paper_disturbed.clone();
        for (a, b, r) in chosen {
            text.replace_range(a..b, &r);
        }
        if truncate {
            let at = cut.index(text.len());
            if text.is_char_boundary(at) {
                text.truncate(at);
            }
        }
        if let Ok(scenario) = Scenario::from_toml(&text, "fuzz.toml") {
            // A scenario that validates must run (briefly) without a panic,
            // and either finish or stop with a typed error.
            for kind in scenario.controller_ids() {
                let settings = RunSettings {
                    t_end: scenario.simulation.dt * 20.0,
                    record_interval: scenario.simulation.dt,
                    steady_state_from: 0.0,
                    detail_window: None,
                    ..RunSettings::from_scenario(&scenario)
                };
                let _ = run_scenario_with(&scenario, kind, &settings);
            }
        }
    }
}

fn finite_vector(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    proptest::array::uniform3(-range..range).prop_map(Vector3::from)
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn controller_step_gives_a_finite_command_or_a_typed_error(
        kind in prop::sample::select(beyond_disturbed().controller_ids()),
        t in 0.0f64..200.0,
        pose in finite_vector(1e3),
        velocity in finite_vector(1e3),
        reference_pose in finite_vector(10.0),
        magnitude in -6i32..6,
        state_seed in any::<u64>(),
    ) {
        let scenario = beyond_disturbed();
        let built = scenario.build_controller(kind).unwrap();
        let measurement = Measurement { pose, velocity };
        let mut reference: ReferenceSample = scenario.reference.sample(t);
        reference.pose = reference_pose;
        let scale = 10f64.powi(magnitude);
        let model = scenario.robot_model();
        fn step<C: Controller>(
            c: &C,
            t: f64,
            reference: &ReferenceSample,
            measurement: &Measurement,
            seed: u64,
            scale: f64,
            model: &mecanum_control::RobotModel,
        ) -> Result<(), TestCaseError> {
            let n = c.state_dimension();
            let mut state = vec![0.0; n];
            let mut s = seed | 1;
            for v in state.iter_mut() {
                // xorshift: any finite state of the chosen magnitude.
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                *v = ((s % 2_000_001) as f64 / 1e6 - 1.0) * scale;
            }
            match c.evaluate(t, &state, reference, measurement) {
                Ok(ev) => {
                    let command = ev.command();
                    prop_assert!(command.iter().all(|v| v.is_finite()), "{command}");
                    let applied = model.applied_input(
                        measurement.pose.z,
                        &model.wheel_torques(measurement.pose.z, &command).map(|v| v.clamp(-12.0, 12.0)),
                    );
                    let mut d = vec![0.0; n];
                    c.state_derivative(t, &state, &ev, measurement, &applied, &mut d);
                    // States of at most 1e5: the derivative is finite (larger
                    // ones may overflow, which the runner reports as divergence).
                    if scale <= 1e5 {
                        prop_assert!(d.iter().all(|v| v.is_finite()));
                    }
                }
                Err(e) => {
                    // Typed: funnel left (FXAFC-G) or a non-finite value.
                    let text = e.to_string();
                    prop_assert!(!text.is_empty());
                }
            }
            Ok(())
        }
        step(&built, t, &reference, &measurement, state_seed, scale, &model)?;
    }
}

#[test]
fn every_number_of_a_scenario_refuses_nan_and_inf() {
    // The paper scenario with a [sampling], [sensor], [actuator] and [mismatch]
    // table, so every kind of value is covered.
    let text = format!(
        "{}\n[sampling]\nrate = 1000.0\n[sensor]\npose_noise = [1e-3, 1e-3, 2e-3]\nvelocity_noise = [1e-2, 1e-2, 2e-2]\npose_resolution = [0.0, 0.0, 0.0]\nvelocity_resolution = [0.0, 0.0, 0.0]\n[mismatch]\nmass = 1.1\nyaw_inertia = 0.9\nwheel_inertia = 1.0\nfriction = 1.2\n",
        shipped_text("paper-disturbed.toml")
    );
    // The shipped [actuator] table with a lag.
    let text = text.replace("time_constant = 0.0", "time_constant = 0.01");
    Scenario::from_toml(&text, "all.toml").unwrap();
    let spans = number_spans(&text);
    let mut accepted = Vec::new();
    for &(a, b) in &spans {
        // Integers (the odd power, wheel indices) are TOML integers: nan/inf is a type error there.
        for bad in ["nan", "inf", "-inf"] {
            let mut mutated = text.clone();
            mutated.replace_range(a..b, bad);
            if Scenario::from_toml(&mutated, "all.toml").is_ok() {
                let line = text[..a].lines().count();
                accepted.push(format!("line {line}: {} -> {bad}", &text[a..b]));
            }
        }
    }
    assert!(spans.len() > 80, "{}", spans.len());
    assert!(
        accepted.is_empty(),
        "accepted non-finite values:\n{}",
        accepted.join("\n")
    );
}
