//! Every bad input of issue #6: exit code 2, a message naming the file, line,
//! column and key with what is wrong and what is allowed, and nothing written.

mod common;

use common::{mecanum, nominal, stderr};

/// Replaces the first line starting with `key =` (after `section` if given).
fn set(text: &str, section: Option<&str>, key: &str, value: &str) -> String {
    let mut out = Vec::new();
    let mut in_section = section.is_none();
    let mut done = false;
    for line in text.lines() {
        if let Some(s) = section {
            if line.trim_start().starts_with('[') {
                in_section = line.trim_start().starts_with(&format!("[{s}]"));
            }
        }
        let is_key = line.split('=').next().map(str::trim) == Some(key);
        if in_section && !done && is_key {
            out.push(if value.is_empty() {
                String::new()
            } else {
                format!("{key} = {value}")
            });
            done = true;
        } else {
            out.push(line.to_string());
        }
    }
    assert!(done, "no `{key}` in {section:?}");
    out.join("\n") + "\n"
}

/// Runs `mecanum run` on the text and checks exit 2, the words and that nothing was written.
fn refused(name: &str, text: &str, words: &[&str]) {
    let dir = common::temp_dir(name);
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let out = mecanum(&["run", "s.toml", "--out", "out"], &dir);
    let stderr = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
    assert!(
        stderr.contains("s.toml:") && stderr.matches(':').count() >= 3,
        "{name}: no file:line:col in {stderr}"
    );
    for w in words {
        assert!(stderr.contains(w), "{name}: `{w}` missing from:\n{stderr}");
    }
    assert!(
        !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"),
        "{name}: {stderr}"
    );
    assert!(
        !dir.join("out").exists(),
        "{name}: wrote an output directory"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_key_suggests_the_right_one() {
    refused(
        "unknown-key",
        &nominal().replacen("\nmass = 8.0", "\nmas = 8.0", 1),
        &[
            "s.toml:22:1",
            "robot.mas",
            "unknown field `mas`",
            "did you mean `mass`?",
        ],
    );
    refused(
        "unknown-controller-table",
        &nominal().replace("[controllers.stsmc", "[controllers.stsmcc"),
        &[
            "controllers",
            "unknown variant `stsmcc`",
            "did you mean `stsmc`?",
        ],
    );
    refused(
        "unknown-gain",
        &nominal().replace("k1 = 2.0", "k1 = 2.0\nk3 = 0.1"),
        &[
            "controllers.stsmc.gains",
            "unknown field `k3`",
            "did you mean `k1`?",
        ],
    );
    refused(
        "unknown-section",
        &format!("{}\n[sampler]\nrate = 1000.0\n", nominal()),
        &["unknown field `sampler`", "did you mean `sampling`?"],
    );
}

#[test]
fn wrong_type_and_missing_key() {
    refused(
        "wrong-type",
        &set(
            &nominal(),
            Some("controllers.fxafc-g.gains"),
            "psi",
            "\"fast\"",
        ),
        &[
            "controllers.fxafc-g.gains.psi",
            "invalid type",
            "expected f64",
        ],
    );
    refused(
        "missing-key",
        &set(&nominal(), Some("actuator"), "torque_limit", ""),
        &["actuator", "missing field `torque_limit`"],
    );
}

#[test]
fn non_finite_values() {
    refused(
        "nan-mass",
        &set(&nominal(), Some("robot"), "mass", "nan"),
        &["robot.mass", "finite number", "nan and inf are not allowed"],
    );
    refused(
        "inf-radius",
        &set(&nominal(), Some("robot"), "wheel_radius", "inf"),
        &["robot.wheel_radius", "finite"],
    );
    refused(
        "nan-gain",
        &set(
            &nominal(),
            Some("controllers.fxafc-g.gains"),
            "lambda_f",
            "nan",
        ),
        &["controllers.fxafc-g.gains.lambda_f", "finite"],
    );
    refused(
        "inf-friction",
        &set(
            &nominal(),
            Some("friction"),
            "base",
            "[inf, 0.4, 0.35, 0.45]",
        ),
        &["friction.base", "finite"],
    );
}

#[test]
fn non_positive_physical_values() {
    refused(
        "negative-mass",
        &set(&nominal(), Some("robot"), "mass", "-8.0"),
        &["robot.mass", "> 0", "-8"],
    );
    refused(
        "zero-inertia",
        &set(&nominal(), Some("robot"), "yaw_inertia", "0.0"),
        &["robot.yaw_inertia", "> 0"],
    );
    refused(
        "zero-wheel-inertia",
        &set(&nominal(), Some("robot"), "wheel_inertia", "0.0"),
        &["robot.wheel_inertia", "> 0"],
    );
    refused(
        "zero-radius",
        &set(&nominal(), Some("robot"), "wheel_radius", "0.0"),
        &["robot.wheel_radius", "> 0"],
    );
    refused(
        "zero-step",
        &set(&nominal(), Some("simulation"), "dt", "0.0"),
        &["simulation.dt", "> 0"],
    );
    refused(
        "negative-horizon",
        &set(&nominal(), Some("simulation"), "t_end", "-5.0"),
        &["simulation.t_end", "> 0"],
    );
    refused(
        "zero-torque-limit",
        &set(&nominal(), Some("actuator"), "torque_limit", "0.0"),
        &["actuator.torque_limit", "> 0"],
    );
}

#[test]
fn steps_that_do_not_fit() {
    refused(
        "step-above-horizon",
        &set(&nominal(), Some("simulation"), "dt", "200.0"),
        &["simulation.dt", "larger than the horizon"],
    );
    refused(
        "horizon-not-whole-steps",
        &set(&nominal(), Some("simulation"), "t_end", "100.00005"),
        &["simulation.t_end", "whole number of steps"],
    );
    let sampled = format!("{}\n[sampling]\nrate = 3000.0\n", nominal());
    refused(
        "period-not-multiple",
        &sampled,
        &["sampling.rate", "whole multiple", "simulation.dt"],
    );
    let sensor_alone = format!("{}\n[sensor]\npose_noise = [1e-3, 1e-3, 1e-3]\n", nominal());
    refused(
        "sensor-without-sampling",
        &sensor_alone,
        &["sensor", "needs a [sampling] table"],
    );
}

#[test]
fn funnel_problems() {
    refused(
        "eta-order",
        &set(
            &nominal(),
            Some("controllers.fxafc-g.funnel"),
            "eta0",
            "0.005",
        ),
        &["controllers.fxafc-g.funnel.eta0", "eta0 > eta_inf > 0"],
    );
    refused(
        "eta-inf-zero",
        &set(
            &nominal(),
            Some("controllers.fxafc-g.funnel"),
            "eta_inf",
            "0.0",
        ),
        &["controllers.fxafc-g.funnel.eta_inf", "> 0"],
    );
    refused(
        "infeasible-start",
        &set(
            &nominal(),
            Some("controllers.fxafc-g.funnel"),
            "eta0",
            "4.0",
        ),
        &[
            "controllers.fxafc-g.funnel.eta0",
            "infeasible from the start on axis x",
            "|e(0)| = 5",
            "(by 1)",
            "raise eta0 above 5",
        ],
    );
}

#[test]
fn observer_problems() {
    refused(
        "p1-not-hurwitz",
        &set(
            &nominal(),
            Some("controllers.fxafc-g.observer.fxeso"),
            "k_x",
            "-10.0",
        ),
        &[
            "controllers.fxafc-g.observer.fxeso.k_x",
            "P1",
            "not Hurwitz",
            "k_x = -10",
        ],
    );
    refused(
        "p2-not-hurwitz",
        &set(
            &nominal(),
            Some("controllers.fxafc-g.observer.fxeso"),
            "h_d",
            "0.0",
        ),
        &[
            "controllers.fxafc-g.observer.fxeso.h_d",
            "P2",
            "not Hurwitz",
            "h_d = 0",
        ],
    );
    refused(
        "mu-range",
        &set(
            &set(
                &nominal(),
                Some("controllers.fxafc-g.observer.fxeso"),
                "mu1",
                "1.2",
            ),
            Some("controllers.fxafc-g.observer.fxeso"),
            "mu2",
            "1.4",
        ),
        &["mu1", "out of range", "0 < mu1, mu2 < 1 < nu1, nu2"],
    );
    refused(
        "nu-range",
        &set(
            &set(
                &nominal(),
                Some("controllers.fxafc-g.observer.fxeso"),
                "nu1",
                "0.9",
            ),
            Some("controllers.fxafc-g.observer.fxeso"),
            "nu2",
            "0.8",
        ),
        &["nu1", "out of range"],
    );
    refused(
        "mu2-relation",
        &set(
            &nominal(),
            Some("controllers.fxafc-g.observer.fxeso"),
            "mu2",
            "0.5",
        ),
        &[
            "controllers.fxafc-g.observer.fxeso.mu2",
            "must equal 0.6",
            "mu2 = 2 mu1 - 1",
        ],
    );
    refused(
        "nu2-relation",
        &set(
            &nominal(),
            Some("controllers.fxafc-g.observer.fxeso"),
            "nu2",
            "1.5",
        ),
        &["controllers.fxafc-g.observer.fxeso.nu2", "nu2 = 2 nu1 - 1"],
    );
    refused(
        "linear-eso",
        &set(
            &nominal(),
            Some("controllers.stsmc.observer.linear"),
            "beta2",
            "-1.0",
        ),
        &["controllers.stsmc.observer.linear.beta2", "not Hurwitz"],
    );
}

#[test]
fn controller_gain_problems() {
    refused(
        "even-power",
        &set(
            &nominal(),
            Some("controllers.fxafc-g.gains"),
            "power",
            "[4, 3]",
        ),
        &[
            "controllers.fxafc-g.gains.power",
            "ratio of odd integers greater than 1",
        ],
    );
    refused(
        "power-below-one",
        &set(
            &nominal(),
            Some("controllers.fxafc-g.gains"),
            "power",
            "[3, 5]",
        ),
        &[
            "controllers.fxafc-g.gains.power",
            "odd integers greater than 1",
        ],
    );
    refused(
        "psi-zero",
        &set(&nominal(), Some("controllers.fxafc-g.gains"), "psi", "0.0"),
        &["controllers.fxafc-g.gains.psi", "> 0"],
    );
}

#[test]
fn fuzzy_set_problems() {
    let section = Some("controllers.fxafc-g.fuzzy");
    refused(
        "empty-spreads",
        &set(
            &nominal(),
            section,
            "spreads",
            "[[], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]",
        ),
        &[
            "controllers.fxafc-g.fuzzy.spreads",
            "input 0 (theta)",
            "same number of entries",
            "centres has 3, spreads has 0",
        ],
    );
    refused(
        "zero-spread",
        &set(
            &nominal(),
            section,
            "spreads",
            "[[1.0, 0.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]",
        ),
        &["controllers.fxafc-g.fuzzy.spreads", "> 0"],
    );
    let none = set(
        &set(
            &nominal(),
            section,
            "centres",
            "[[], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]]",
        ),
        section,
        "spreads",
        "[[], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]",
    );
    refused(
        "zero-sets",
        &none,
        &[
            "controllers.fxafc-g.fuzzy.centres",
            "has 0 sets; allowed 1..=15",
        ],
    );
    let fifteen: Vec<String> = (0..15).map(|i| format!("{}.0", i)).collect();
    let c = format!("[{}]", fifteen.join(", "));
    let s = format!("[{}]", vec!["1.0"; 15].join(", "));
    let many = set(
        &set(
            &nominal(),
            section,
            "centres",
            &format!("[{c}, {c}, {c}, {c}]"),
        ),
        section,
        "spreads",
        &format!("[{s}, {s}, {s}, {s}]"),
    );
    refused(
        "too-many-rules",
        &many,
        &["controllers.fxafc-g.fuzzy", "50625 rules", "at most 10000"],
    );
    let sixteen: Vec<String> = (0..16).map(|i| format!("{}.0", i)).collect();
    let wide = set(
        &set(
            &nominal(),
            section,
            "centres",
            &format!(
                "[[{}], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]]",
                sixteen.join(", ")
            ),
        ),
        section,
        "spreads",
        &format!(
            "[[{}], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]",
            vec!["1.0"; 16].join(", ")
        ),
    );
    refused("too-many-sets", &wide, &["has 16 sets; allowed 1..=15"]);
}

#[test]
fn unknown_names() {
    refused(
        "unknown-plant",
        &set(&nominal(), Some("plant"), "model", "\"bicycle\""),
        &["plant.model", "unknown variant `bicycle`", "wheel-space"],
    );
    refused(
        "plant-typo",
        &set(&nominal(), Some("plant"), "model", "\"wheelspace\""),
        &["did you mean `wheel-space`?"],
    );
    let dir = common::temp_dir("unknown-controller");
    std::fs::write(dir.join("s.toml"), nominal()).unwrap();
    let out = mecanum(
        &["run", "s.toml", "--controller", "pid", "--out", "out"],
        &dir,
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("invalid value 'pid'"), "{stderr}");
    for name in mecanum_sim::ControllerId::NAMES {
        assert!(stderr.contains(name), "{name} missing from: {stderr}");
    }
    assert!(!dir.join("out").exists());
}

fn sweep_refused(name: &str, sweep: &str, extra_args: &[&str], words: &[&str]) {
    let dir = common::temp_dir(name);
    std::fs::write(dir.join("base.toml"), nominal()).unwrap();
    std::fs::write(dir.join("sweep.toml"), sweep).unwrap();
    let mut args = vec!["sweep", "sweep.toml", "--out", "out"];
    args.extend_from_slice(extra_args);
    let out = mecanum(&args, &dir);
    let stderr = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
    for w in words {
        assert!(stderr.contains(w), "{name}: `{w}` missing from:\n{stderr}");
    }
    assert!(
        !dir.join("out").exists(),
        "{name}: wrote an output directory"
    );
}

const SWEEP: &str = "scenario = \"base.toml\"\ncontrollers = [\"stsmc\"]\nsamples = 4\nseed = 1\n[overrides]\n\"simulation.t_end\" = 1.0\n\"simulation.dt\" = 1e-3\n\"simulation.steady_state_from\" = 0.5\n\"simulation.detail_window\" = [0.0, 0.5]\n[[parameter]]\nkey = \"mismatch.mass\"\ndistribution = \"uniform\"\nlow = 0.9\nhigh = 1.1\n";

#[test]
fn sweep_problems() {
    sweep_refused(
        "low-above-high",
        &SWEEP.replace("low = 0.9", "low = 1.5"),
        &[],
        &[
            "sweep.toml:",
            "parameter[0].low",
            "low = 1.5 is greater than high = 1.1",
        ],
    );
    sweep_refused(
        "sweep-key-typo",
        &SWEEP.replace("mismatch.mass", "robot.mas"),
        &[],
        &["parameter[0].key", "did you mean `mass`?"],
    );
    sweep_refused(
        "sweep-controller",
        &SWEEP.replace("[\"stsmc\"]", "[\"lqr\"]"),
        &[],
        &["controllers[0]", "unknown controller \"lqr\""],
    );
    sweep_refused(
        "sweep-distribution",
        &SWEEP.replace("\"uniform\"", "\"unifrom\""),
        &[],
        &["parameter[0].distribution", "did you mean `uniform`?"],
    );
    sweep_refused(
        "too-many-samples",
        &SWEEP.replace("samples = 4", "samples = 2000000"),
        &[],
        &["samples", "between 1 and 1000000", "about 1 KB per run"],
    );
    // Override problems point at the quoted key inside [overrides] (line 7).
    sweep_refused(
        "override-invalid-value",
        &SWEEP.replace("\"simulation.dt\" = 1e-3", "\"simulation.dt\" = -1e-3"),
        &[],
        &[
            "sweep.toml:7:1",
            "overrides.\"simulation.dt\"",
            "must be a finite number > 0",
        ],
    );
    sweep_refused(
        "override-misspelt-table",
        &SWEEP.replace("\"simulation.dt\" = 1e-3", "\"simulaton.dt\" = 1e-3"),
        &[],
        &[
            "sweep.toml:7:1",
            "unknown field `simulaton`",
            "did you mean `simulation`?",
        ],
    );
    sweep_refused(
        "override-not-an-array",
        &SWEEP.replace("\"simulation.dt\" = 1e-3", "\"simulation.dt[2]\" = 1e-3"),
        &[],
        &["sweep.toml:7:1", "not an array"],
    );
    sweep_refused(
        "missing-base-scenario",
        &SWEEP.replace("base.toml", "nope.toml"),
        &[],
        &[
            "sweep.toml:1:1",
            "the base scenario",
            "nope.toml",
            "cannot read",
        ],
    );
    for spec in ["3/2", "0/0", "1/0", "x"] {
        sweep_refused(
            &format!("shard-{}", spec.replace('/', "-")),
            SWEEP,
            &["--shard", spec],
            &["--shard", "1 <= K <= N"],
        );
    }
}

#[test]
fn huge_files_are_refused_before_reading() {
    let dir = common::temp_dir("huge");
    let mut text = String::from(&nominal());
    text.push_str(&format!("\n# {}\n", "x".repeat(17 * 1024 * 1024)));
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let out = mecanum(&["run", "s.toml", "--out", "out"], &dir);
    let stderr = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("at most 16777216 bytes"), "{stderr}");
    assert!(!dir.join("out").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_reports_the_theory() {
    let dir = common::temp_dir("check");
    std::fs::write(dir.join("s.toml"), nominal()).unwrap();
    let out = mecanum(&["check", "s.toml"], &dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for w in [
        "valid",
        "-5.0000 + 11.1803i",
        "Observer fixed-time bound T_b <=",
        "Tracking fixed-time bound T <=",
        "| x | 5 | 100 | 95 |",
        "varpi",
        "Linear ESO: poles -10.0000, -10.0000",
    ] {
        assert!(stdout.contains(w), "`{w}` missing from:\n{stdout}");
    }
    // check validates like run: a bad file exits 2.
    std::fs::write(
        dir.join("bad.toml"),
        set(&nominal(), Some("robot"), "mass", "0.0"),
    )
    .unwrap();
    let out = mecanum(&["check", "bad.toml"], &dir);
    assert_eq!(out.status.code(), Some(2));
    let out = mecanum(&["check", "s.toml", "--p", "1.5"], &dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--p 1.5: must be in (0, 1)"));
}

/// Issue 22: `compare scenarios/beyond/*.toml` picked up the sweep file in
/// that folder and said "invalid type: sequence"; a sweep file given as a
/// scenario says what it is.
#[test]
fn a_sweep_file_given_as_a_scenario_says_it_is_a_sweep_file() {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    for args in [
        &["run", "scenarios/beyond/sweep-disturbed-1khz.toml"][..],
        &["check", "scenarios/sweep-disturbed-1khz.toml"][..],
        &[
            "compare",
            "scenarios/beyond/wheel-space-nominal.toml",
            "scenarios/beyond/sweep-disturbed-1khz.toml",
            "--out",
            "/nonexistent/never-written",
        ][..],
    ] {
        let o = mecanum(args, root);
        common::assert_refused(&o, &["this is a sweep file", "mecanum sweep"]);
    }
}
