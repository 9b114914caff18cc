//! `mecanum compare` and the feasibility part of `mecanum check`.

mod common;

use std::path::Path;

use common::{mecanum, stderr};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

#[test]
fn compare_runs_every_pair_and_writes_tables_figures_and_traces() {
    let dir = common::temp_dir("pairs");
    let out = dir.join("out");
    let o = mecanum(
        &[
            "compare",
            "scenarios/beyond/rigid-body-nominal.toml",
            "scenarios/beyond/wheel-space-nominal.toml",
            "--controllers",
            "fxafc-g,fxafc-gs,stsmc",
            "--dt",
            "1e-3",
            "--set",
            "simulation.t_end=8.0",
            "--set",
            "simulation.steady_state_from=6.0",
            "--set",
            "simulation.detail_window=[6.0,6.5]",
            "--out",
            out.to_str().unwrap(),
        ],
        root(),
    );
    // FXAFC-G stops on the rigid-body plant: the command says so (exit 1)
    // after writing everything.
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("1 of 6 runs stopped early"),
        "{}",
        stderr(&o)
    );
    assert!(
        stderr(&o).contains("warning: rigid-body-nominal"),
        "{}",
        stderr(&o)
    );
    for file in [
        "compare.md",
        "compare.json",
        "rigid-body-nominal-errors.png",
        "rigid-body-nominal-errors.svg",
        "rigid-body-nominal-torques.png",
        "wheel-space-nominal-errors.png",
        "rigid-body-nominal-fxafc-g.partial.csv",
        "rigid-body-nominal-fxafc-gs.csv",
        "wheel-space-nominal-fxafc-g.csv",
        "wheel-space-nominal-fxafc-gs.csv",
    ] {
        assert!(out.join(file).exists(), "{file} missing");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 6);
    let find = |scenario: &str, controller: &str| {
        runs.iter()
            .find(|r| r["scenario"] == scenario && r["controller"] == controller)
            .unwrap()
    };
    let stopped = find("rigid-body-nominal", "fxafc-g");
    assert_eq!(stopped["completed"], false);
    assert!(stopped["failure"].as_str().unwrap().contains("axis y"));
    let widened = find("rigid-body-nominal", "fxafc-gs");
    assert_eq!(widened["completed"], true);
    assert_eq!(widened["overall"]["prescribed_funnel_kept"], false);
    assert!(
        widened["axes"]["y"]["widening"]["max_ratio"]
            .as_f64()
            .unwrap()
            > 1.0
    );
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    // It finished, but only by widening its own funnel: labelled as sweeps do.
    assert!(
        md.contains("| rigid-body-nominal | fxafc-gs | 0.001 | widened: finished inside its own funnel only by widening it"),
        "{md}"
    );
    assert!(
        md.contains("| wheel-space-nominal | fxafc-gs | 0.001 | completed |")
            || !md.contains("| wheel-space-nominal |"),
        "{md}"
    );
    // The trace has the enforced funnel beside the prescribed one.
    let csv = std::fs::read_to_string(out.join("rigid-body-nominal-fxafc-gs.csv")).unwrap();
    assert!(csv.lines().next().unwrap().ends_with(",rho1,rho2,rho3"));
    // A controller without a funnel has no rho columns (they would repeat eta).
    let csv = std::fs::read_to_string(out.join("rigid-body-nominal-stsmc.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.ends_with(",w1,w2,w3,w4,traction1,traction2,traction3,traction4")
            && !header.contains("rho"),
        "{header}"
    );
    let row = csv.lines().nth(1).unwrap();
    assert_eq!(row.split(',').count(), header.split(',').count(), "{row}");
}

#[test]
fn compare_refuses_bad_input_before_writing_anything() {
    let dir = common::temp_dir("bad");
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let cases: [(&[&str], &str); 4] = [
        (&["--set", "robot.mass"], "give KEY=VALUE"),
        (&["--set", "robot.mass=-1.0"], "`robot.mass`"),
        (&["--set", "robot.masss=1.0"], "masss"),
        (&["--controllers", "fxafc-gs,pid"], "invalid value 'pid'"),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["compare", "scenarios/paper-nominal.toml", "--out", out];
        args.extend_from_slice(extra);
        let o = mecanum(&args, root());
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(expected), "{extra:?}: {}", stderr(&o));
        assert!(!Path::new(out).exists(), "{extra:?} wrote {out}");
    }
}

#[test]
fn check_prints_the_feasibility_margins_and_warns_where_they_fail() {
    let o = mecanum(
        &["check", "scenarios/beyond/rigid-body-nominal.toml"],
        root(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("## Can the prescribed funnel be followed"),
        "{text}"
    );
    assert!(
        text.contains("| x |") && text.contains("**not shown feasible**"),
        "{text}"
    );
    assert!(
        text.contains("**warning:** the prescribed funnel is not shown"),
        "{text}"
    );
    // With a 20 N m limit the condition holds: no warning.
    let dir = common::temp_dir("check");
    let scenario = format!(
        "extends = {:?}\n\n[actuator]\ntorque_limit = 20.0\n",
        root()
            .join("scenarios/beyond/rigid-body-nominal.toml")
            .display()
            .to_string()
    );
    std::fs::write(dir.join("strong.toml"), scenario).unwrap();
    let o = mecanum(&["check", "strong.toml"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && !text.contains("**warning:**"),
        "{text}"
    );
}

#[test]
fn check_says_where_measurement_noise_goes_for_each_controller() {
    let o = mecanum(&["check", "scenarios/paper-disturbed-1khz.toml"], root());
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let section = &text[text
        .find("## Where measurement noise goes")
        .expect("the section")..];
    // One table per controller, six channels each, the step taken at the
    // sensor's sigma (1 mm on x).
    for controller in ["### FXAFC-G\n", "### FXAFC\n", "### STSMC\n"] {
        assert!(section.contains(controller), "{section}");
    }
    let direct_x = |controller: &str| -> f64 {
        let table = &section[section.find(controller).unwrap()..];
        let row = table
            .lines()
            .find(|l| l.starts_with("| x (m) | 0.001 |"))
            .unwrap();
        row.split('|').nth(3).unwrap().trim().parse().unwrap()
    };
    // FXAFC-G amplifies pose noise hundreds of times more than STSMC.
    assert!(
        direct_x("### FXAFC-G") > 100.0 * direct_x("### STSMC"),
        "{section}"
    );
    assert!(
        section.contains("By term, channel x: funnel transform"),
        "{section}"
    );
    // With --out, the figure too; a second time only with --force.
    let dir = common::temp_dir("noise-figure");
    let scenario = root().join("scenarios/paper-disturbed-1khz.toml");
    let run = |force: bool| {
        let scenario = scenario.to_str().unwrap();
        let mut a = vec!["check", scenario, "--out", "figs"];
        if force {
            a.push("--force");
        }
        mecanum(&a, &dir)
    };
    assert!(run(false).status.success());
    let png = dir.join("figs/disturbed-1khz-noise-gain.png");
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    assert_eq!(
        run(false).status.code(),
        Some(2),
        "a second --out into the same directory"
    );
    assert!(run(true).status.success());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_stopped_run_has_its_stop_time_in_the_table() {
    let dir = common::temp_dir("stopped-at");
    std::fs::write(dir.join("fail.toml"), common::failing_scenario()).unwrap();
    let o = mecanum(
        &[
            "compare",
            "fail.toml",
            "--controllers",
            "fxafc-g,stsmc",
            "--out",
            "out",
        ],
        &dir,
    );
    let said = stderr(&o);
    let table = std::fs::read_to_string(dir.join("out/compare.md"))
        .unwrap_or_else(|e| panic!("{e}: {said}"));
    let rows: Vec<Vec<&str>> = table
        .lines()
        .filter(|l| l.starts_with('|'))
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    // The last column (a reason's escaped `\|` splits the cells before it).
    let last = |r: &Vec<&str>| r[r.len() - 2].to_string();
    assert!(last(&rows[0]).starts_with("stopped at"), "{table}");
    let cell = |controller: &str| last(rows.iter().find(|r| r.contains(&controller)).unwrap());
    let t: f64 = cell("fxafc-g")
        .parse()
        .unwrap_or_else(|_| panic!("{table}"));
    assert!((3.0..5.0).contains(&t), "{t}");
    // The run that reached the horizon has none.
    assert_eq!(cell("stsmc"), "-");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The overall figures of `compare.json`'s runs, in order.
fn overall(out: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(out.join("compare.json")).unwrap();
    let record: serde_json::Value = serde_json::from_str(&text).unwrap();
    record["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["overall"].clone())
        .collect()
}

/// `compare --robot`: a configuration on another file's robot runs as that
/// file does when the configurations agree (here `identify/robot.toml`
/// is `deploy/nominal.toml` on a heavier robot, sampled at 1 kHz), and the
/// tables the robot gives cannot be changed by `--set` beside it.
#[test]
fn compare_on_a_robot_runs_the_configuration_on_that_robots_plant() {
    let dir = common::temp_dir("on-robot");
    let run = |args: &[&str], out: &str| {
        let mut all = vec![
            "compare",
            "--controllers",
            "stsmc",
            "--t-end",
            "3",
            "--out",
            out,
        ];
        all.extend_from_slice(args);
        let o = mecanum(&all, root());
        assert!(o.status.success(), "{}", stderr(&o));
        overall(&dir.join(out.rsplit('/').next().unwrap()))
    };
    let out = |name: &str| dir.join(name).display().to_string();
    let own = run(&["scenarios/identify/robot.toml"], &out("own"));
    let moved = run(
        &[
            "scenarios/deploy/nominal.toml",
            "--robot",
            "scenarios/identify/robot.toml",
            "--set",
            "sampling.rate=1000.0",
            "--set",
            "simulation.record_interval=0.001",
        ],
        &out("moved"),
    );
    let nominal = run(
        &[
            "scenarios/deploy/nominal.toml",
            "--set",
            "sampling.rate=1000.0",
            "--set",
            "simulation.record_interval=0.001",
        ],
        &out("nominal"),
    );
    let rmse = |o: &[serde_json::Value]| o[0]["rmse"].as_f64().unwrap();
    let (a, b, c) = (rmse(&own), rmse(&moved), rmse(&nominal));
    assert!(
        (a - b).abs() <= 1e-9 * a,
        "on its own {a}, moved onto it {b}"
    );
    assert!(
        (a - c).abs() > 1e-6 * a,
        "the robot changed nothing: {a} and {c}"
    );

    let refused = mecanum(
        &[
            "compare",
            "scenarios/deploy/nominal.toml",
            "--robot",
            "scenarios/identify/robot.toml",
            "--set",
            "mismatch.mass=2.0",
            "--out",
            &out("refused"),
        ],
        root(),
    );
    common::assert_refused(&refused, &["mismatch.mass", "[mismatch]", "robot gives"]);
    let other = mecanum(
        &[
            "compare",
            "scenarios/deploy/nominal.toml",
            "--robot",
            "scenarios/identify/robot.toml",
            "--set",
            "robot.half_length=0.4",
            "--out",
            &out("refused"),
        ],
        root(),
    );
    common::assert_refused(&other, &["--robot", "half_length", "geometry"]);
    assert!(!dir.join("refused").exists());
}
