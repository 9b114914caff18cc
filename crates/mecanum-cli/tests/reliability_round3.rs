//! The third reliability round: each test reproduces a numbered case of the
//! round's report first, then variants of it. Named after the defect.

mod common;

use std::path::Path;
use std::process::Output;
use std::time::{Duration, Instant};

use common::{assert_refused, longest_digit_run, mecanum, short, stderr};

fn no_panic(o: &Output) -> String {
    let e = stderr(o);
    assert_ne!(o.status.code(), Some(101), "panicked: {e}");
    assert!(!e.contains("panicked"), "{e}");
    e
}

/// Case 1: `check` and `compare` panicked on a funnel no witness stays in.
#[test]
fn a_funnel_without_a_witness_is_not_shown_feasible_in_check_and_compare() {
    let dir = common::temp_dir("no-witness");
    let cases = [
        short().replacen("decay_rate = 1.0", "decay_rate = 10.0", 1),
        short().replacen("decay_rate = 1.0", "decay_rate = 1e300", 1),
        short().replace("pose = [0.0, 0.0, 0.0]", "pose = [50.0, 0.0, 0.0]"),
    ];
    for (k, text) in cases.iter().enumerate() {
        assert_ne!(text, &short(), "case {k} edits the scenario");
        let file = format!("s{k}.toml");
        std::fs::write(dir.join(&file), text).unwrap();
        let o = mecanum(&["check", &file], &dir);
        let out = String::from_utf8_lossy(&o.stdout);
        no_panic(&o);
        assert!(o.status.success(), "case {k}: {}", stderr(&o));
        assert!(out.contains("funnel"), "case {k}: {out}");
        let out_dir = format!("c{k}");
        let o = mecanum(
            &[
                "compare",
                &file,
                "--controllers",
                "stsmc",
                "--out",
                &out_dir,
            ],
            &dir,
        );
        no_panic(&o);
        assert!(dir.join(&out_dir).join("compare.md").exists(), "case {k}");
    }
    let o = mecanum(&["check", "s0.toml"], &dir);
    assert!(String::from_utf8_lossy(&o.stdout).contains("not shown feasible"));
}

/// Case 2: `replay --torques /dev/zero` grew to 4 GB and aborted.
#[test]
fn an_endless_torque_log_is_refused_with_bounded_memory() {
    let dir = common::temp_dir("dev-zero");
    let started = Instant::now();
    let o = mecanum(&["replay", "--torques", "/dev/zero", "--out", "out"], &dir);
    assert_refused(&o, &["longer than"]);
    assert!(started.elapsed() < Duration::from_secs(20));
    // A binary file with no newline is refused the same way.
    std::fs::write(dir.join("blob.csv"), vec![b'1'; 200_000]).unwrap();
    let o = mecanum(&["replay", "--torques", "blob.csv", "--out", "out2"], &dir);
    assert_refused(&o, &["longer than"]);
}

/// Case 3: `compare --controllers stsmc,stsmc` ran both, then failed to write.
#[test]
fn a_controller_named_twice_is_refused_before_anything_runs() {
    let dir = common::temp_dir("twice");
    std::fs::write(dir.join("s.toml"), short()).unwrap();
    for list in ["stsmc,stsmc", "fxafc-g,stsmc,fxafc-g"] {
        let o = mecanum(
            &["compare", "s.toml", "--controllers", list, "--out", "out"],
            &dir,
        );
        assert_refused(&o, &["twice"]);
        assert!(!dir.join("out").exists(), "{list}: nothing may be written");
    }
}

/// Case 15: a drive lag faster than RK4 can integrate was reported as the
/// controller diverging.
#[test]
fn a_drive_lag_too_fast_for_the_step_is_refused_with_its_key() {
    let dir = common::temp_dir("lag");
    for lag in ["1e-5", "4e-4", "1e-300"] {
        let text = short().replace("time_constant = 0.0", &format!("time_constant = {lag}"));
        assert_ne!(text, short());
        std::fs::write(dir.join("s.toml"), &text).unwrap();
        assert_refused(
            &mecanum(&["check", "s.toml"], &dir),
            &["actuator.time_constant", "too fast", "dt"],
        );
        assert_refused(
            &mecanum(
                &["run", "s.toml", "--controller", "stsmc", "--out", "o"],
                &dir,
            ),
            &["actuator.time_constant"],
        );
    }
    // At half a step and above it runs.
    let text = short().replace("time_constant = 0.0", "time_constant = 5e-4");
    std::fs::write(dir.join("s.toml"), &text).unwrap();
    assert!(mecanum(&["check", "s.toml"], &dir).status.success());
}

/// Case 16: a table reaching t = 1e16 passed `check`, then the run lost the
/// path to round-off.
#[test]
fn a_table_time_too_large_for_the_step_is_refused() {
    let dir = common::temp_dir("table-time");
    let scenario = common::shipped_standalone("custom-path.toml");
    for last in ["1e16", "1e20", "1e300"] {
        let csv = format!("{}{last},0,0,0\n", common::shipped("custom-path.csv"));
        std::fs::write(dir.join("custom-path.csv"), csv).unwrap();
        std::fs::write(dir.join("s.toml"), &scenario).unwrap();
        assert_refused(
            &mecanum(&["check", "s.toml"], &dir),
            &["reference.table.file", "too large to be resolved"],
        );
    }
}

/// Case 20: a NaN waypoint `x` was reported at the `t` line.
#[test]
fn a_bad_waypoint_is_named_by_its_own_column() {
    let dir = common::temp_dir("waypoints");
    let text = short().replace(
        "[reference.lemniscate]    # (48)",
        "[reference.waypoints]\nt = [0.0, 0.5, 1.0, 2.0]\nx = [0.0, nan, 2.0, 1.0]\ny = [0.0, 0.0, 0.0, 0.0]\ntheta = [0.0, 0.0, 0.0, 0.0]\n[unused.lemniscate]",
    );
    // Drop the lemniscate's own keys with the table they were in.
    let text: String = text
        .lines()
        .filter(|l| !l.contains("_amplitude") && !l.contains("_frequency"))
        .filter(|l| *l != "[unused.lemniscate]")
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(dir.join("s.toml"), &text).unwrap();
    let o = mecanum(&["check", "s.toml"], &dir);
    assert_refused(&o, &["reference.waypoints.x[1]"]);
    let e = stderr(&o);
    assert!(!e.contains("waypoints.t"), "{e}");
}

/// Case 22: `--set robot.mass=1e400` said "invalid type: string".
#[test]
fn an_out_of_range_number_says_so() {
    let dir = common::temp_dir("range");
    std::fs::write(dir.join("s.toml"), short()).unwrap();
    for (set, words) in [
        ("robot.mass=1e400", &["out of range for f64"][..]),
        ("robot.mass=-1e999", &["out of range for f64"][..]),
        (
            "sensor.delay_samples=18446744073709551615",
            &["out of range for an integer"][..],
        ),
    ] {
        let o = mecanum(&["compare", "s.toml", "--set", set, "--out", "out"], &dir);
        assert_refused(&o, words);
        assert!(!stderr(&o).contains("invalid type"), "{}", stderr(&o));
    }
}

/// Case 24: `check` printed `T_b <= NaN s` and 300-digit numbers.
#[test]
fn check_prints_no_nan_and_no_endless_digits() {
    let dir = common::temp_dir("check-numbers");
    std::fs::write(dir.join("s.toml"), short()).unwrap();
    let o = mecanum(&["check", "s.toml", "--q2", "1e308,0,1e308"], &dir);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.contains("NaN"), "{out}");
    assert!(
        out.contains("no bound for these gains and weights"),
        "{out}"
    );
    // An initial pose of 1e300 inside a funnel of 1e301.
    let text = short()
        .replace("pose = [0.0, 0.0, 0.0]", "pose = [1e300, 0.0, 0.0]")
        .replace("eta0 = 100.0", "eta0 = 1e301");
    assert_ne!(text, short());
    std::fs::write(dir.join("big.toml"), &text).unwrap();
    let o = mecanum(&["check", "big.toml"], &dir);
    let out = String::from_utf8_lossy(&o.stdout).to_string() + &stderr(&o);
    no_panic(&o);
    let longest_digits = longest_digit_run(&out);
    assert!(
        longest_digits < 30,
        "a {longest_digits}-digit number: {out}"
    );
}

/// Case 25: a CSV header naming a column twice was accepted.
#[test]
fn a_csv_header_with_a_repeated_column_is_refused() {
    let dir = common::temp_dir("repeated");
    let csv = common::shipped("custom-path.csv").replace("t,x,y,theta", "t,x,y,theta,x");
    std::fs::write(dir.join("custom-path.csv"), csv).unwrap();
    std::fs::write(
        dir.join("s.toml"),
        common::shipped_standalone("custom-path.toml"),
    )
    .unwrap();
    assert_refused(&mecanum(&["check", "s.toml"], &dir), &["`x` twice"]);
    let log = "t,tau1,tau2,tau3,tau4,tau1\n0,0,0,0,0,0\n1,0,0,0,0,0\n";
    std::fs::write(dir.join("log.csv"), log).unwrap();
    assert_refused(
        &mecanum(&["replay", "--torques", "log.csv", "--out", "r"], &dir),
        &["`tau1` twice"],
    );
    assert!(!Path::new(&dir.join("r")).exists());
}

/// Case 8: a scenario named `v1.2` wrote its three figures to `v1.png`, and
/// in `compare` scenarios `v1.2` and `v1.3` overwrote each other's figures.
#[test]
fn names_with_dots_keep_every_output_apart() {
    let dir = common::temp_dir("dots");
    let named =
        |name: &str| short().replacen("name = \"nominal\"", &format!("name = \"{name}\""), 1);
    assert_ne!(named("v1.2"), short());
    std::fs::write(dir.join("a.toml"), named("v1.2")).unwrap();
    std::fs::write(dir.join("b.toml"), named("v1.3")).unwrap();
    let o = mecanum(
        &["run", "a.toml", "--controller", "stsmc", "--out", "run"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let pngs: Vec<String> = std::fs::read_dir(dir.join("run"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".png"))
        .collect();
    assert_eq!(pngs.len(), 3, "{pngs:?}");
    assert!(
        pngs.iter().all(|n| n.starts_with("v1.2-stsmc-")),
        "{pngs:?}"
    );
    let o = mecanum(
        &[
            "compare",
            "a.toml",
            "b.toml",
            "--controllers",
            "stsmc",
            "--out",
            "cmp",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for stem in ["v1.2-errors", "v1.3-errors", "v1.2-torques", "v1.3-torques"] {
        assert!(
            dir.join("cmp").join(format!("{stem}.png")).exists(),
            "{stem}"
        );
    }
}

/// Case 4: `torque_limit = 1e308` hung drawing the torque figure (an axis
/// with no finite span) after everything else was written.
#[test]
fn figures_of_extreme_ranges_are_drawn_and_the_command_ends() {
    let dir = common::temp_dir("extreme-axes");
    for limit in ["1e308", "9e307", "1e300"] {
        let text = short().replace("torque_limit = 12.0", &format!("torque_limit = {limit}"));
        assert_ne!(text, short());
        std::fs::write(dir.join("s.toml"), &text).unwrap();
        let out = format!("out-{limit}");
        let mut child = common::command()
            .args(["run", "s.toml", "--controller", "stsmc", "--out", &out])
            .current_dir(&dir)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let started = Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break status;
            }
            if started.elapsed() > Duration::from_secs(120) {
                let _ = child.kill();
                panic!("limit {limit}: still drawing after 120 s");
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        assert!(status.success(), "limit {limit}");
        let svg =
            std::fs::read_to_string(dir.join(&out).join("nominal-stsmc-torques.svg")).unwrap();
        let longest_digits = longest_digit_run(&svg);
        assert!(
            longest_digits < 40,
            "limit {limit}: a {longest_digits}-digit label"
        );
    }
}

/// Case 21: a full disk named `nominal-stsmc.partial.csv` and left the
/// `.csv.tmp` behind. (`--force` now removes a stale `.tmp`, so the disk is
/// made full under a run's trace through the library that `run` calls.)
#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_is_named_with_the_file_being_written_and_leaves_nothing() {
    use mecanum_sim::files::output_plan::OutputError;
    use mecanum_sim::files::run_trace::RunTrace;
    use mecanum_sim::simulation::runner::run_scenario_into;
    use mecanum_sim::{ControllerId, RunSettings, Scenario};

    let dir = common::temp_dir("full-disk");
    let scenario = Scenario::from_toml(&short(), "s.toml").unwrap();
    let settings = RunSettings::from_scenario(&scenario);
    // /dev/full in the place of the trace's temporary file.
    std::os::unix::fs::symlink("/dev/full", dir.join("nominal-stsmc.csv.tmp")).unwrap();
    let mut trace = RunTrace::start(
        &dir,
        "nominal-stsmc",
        scenario.trace_columns(ControllerId::Stsmc),
        None,
    )
    .unwrap();
    let failure = run_scenario_into(&scenario, ControllerId::Stsmc, &settings, trace.sink())
        .expect_err("the disk is full");
    let Err(OutputError::Failed(e)) = trace.partial(&failure) else {
        panic!("a full disk is a failure")
    };
    assert!(e.contains("nominal-stsmc.csv: the disk is full"), "{e}");
    assert!(!e.contains("partial.csv"), "{e}");
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|f| f.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert!(left.is_empty(), "{left:?}");
}
